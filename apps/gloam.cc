// gloam: the command-line front end. Subcommands: render, reference, compare, bake, info. Only
// `reference` and `bake` (and render's bake into its cache) use Embree; the rendering libraries
// never link it. Errors in input or options print one line naming the file or option and exit
// with status 2; no output file is written unless the frame rendered.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/args.h"
#include "apps/bake_cmd.h"
#include "apps/compare.h"
#include "apps/reference_cmd.h"
#include "apps/render_cmd.h"
#include "core/error.h"
#include "core/input_file.h"
#include "core/output_file.h"

namespace gloam {
namespace {

const char* kUsage =
    "gloam: a SIMD-first CPU renderer of Quantum Break's lighting pipeline.\n"
    "\n"
    "usage: gloam <command> [options]\n"
    "\n"
    "commands:\n"
    "  render     the lit frame: G-buffer, shadows, AO, the GI volume, direct light, compose and\n"
    "             tone mapping; an EXR of every plane and the PNG image\n"
    "  reference  ray-traced ground truth of a pass (Embree), as an EXR\n"
    "  compare    error metrics of one EXR layer against a reference (RMSE, MAE, relMSE, PSNR,\n"
    "             SSIM, max) and an error heat map\n"
    "  bake       the GI volume of a scene (Embree): one file per 128 m world cell\n"
    "  info       validate a GI cell file and print its header, counts and memory by level\n"
    "\n"
    "Run 'gloam render --help' for the options of a command. Every command also takes:\n"
    "  --allow-outside-paths  files a scene names may lie outside its folder (absolute paths,\n"
    "                         \"..\" or links out of it); by default they are errors\n"
    "  --max-memory MB        the memory budget a file may ask for (default: 3/4 of the\n"
    "                         machine's memory); larger requests are errors naming the field\n"
    "  --allow-empty          a scene file with nothing to draw loads (by default an error)\n";

// An error message as one line a terminal shows whole: control characters (a newline in a
// camera name) escaped, and at most 1,000 characters (a message quoting a 4 MB data URI).
std::string OneLine(const std::string& message) {
  std::string out;
  for (unsigned char c : message) {
    if (out.size() >= 1000) {
      out += "... (" + std::to_string(message.size()) + " characters in all)";
      break;
    }
    if (c < 0x20 || c == 0x7F) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    } else {
      out += char(c);
    }
  }
  return out;
}

// Takes the input-policy options (core/input_file.h) out of args, wherever they stand.
void TakeInputPolicy(std::vector<std::string>& args) {
  InputPolicy& policy = GlobalInputPolicy();
  for (size_t i = 0; i < args.size();) {
    if (args[i] == "--allow-outside-paths") {
      policy.allowOutsidePaths = true;
      args.erase(args.begin() + long(i));
    } else if (args[i] == "--allow-empty") {
      policy.allowEmptyScene = true;
      args.erase(args.begin() + long(i));
    } else if (args[i] == "--max-memory") {
      if (i + 1 >= args.size()) throw InputError("--max-memory", "expects a value in megabytes");
      double mb = 0;
      if (!cli::ParseDecimal(args[i + 1], &mb) || !(mb >= 16 && mb <= 1e9))
        throw InputError("--max-memory", "expects megabytes from 16 to 1e9, got \"" + args[i + 1] + "\"");
      policy.maxMemoryBytes = uint64_t(mb * 1e6);
      args.erase(args.begin() + long(i), args.begin() + long(i) + 2);
    } else {
      ++i;
    }
  }
}

}  // namespace
}  // namespace gloam

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
      std::fputs(gloam::kUsage, args.empty() ? stderr : stdout);
      return args.empty() ? 2 : 0;
    }
    const std::string cmd = args[0];
    args.erase(args.begin());
    gloam::TakeInputPolicy(args);
    gloam::InstallOutputCleanup();
    if (cmd == "render") return gloam::cli::RunRender(args);
    if (cmd == "reference") return gloam::cli::RunReference(args);
    if (cmd == "compare") return gloam::RunCompare(args);
    if (cmd == "bake") return gloam::cli::RunBake(args);
    if (cmd == "info") return gloam::cli::RunInfo(args);
    std::fprintf(stderr, "gloam: error: unknown command '%s'\n\n%s", cmd.c_str(), gloam::kUsage);
    return 2;
  } catch (const gloam::InputError& e) {
    std::fprintf(stderr, "gloam: error: %s\n", gloam::OneLine(e.what()).c_str());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the system refuses (longer than PATH_MAX, a component too long): bad input too.
    std::fprintf(stderr, "gloam: error: %s: %s\n", gloam::OneLine(e.path1().string()).c_str(), e.code().message().c_str());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "gloam: error: out of memory\n");
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gloam: error: %s\n", gloam::OneLine(e.what()).c_str());
    return 3;
  }
}
