// core/output_file.h: a set of outputs is checked before any work and renamed into place only
// when every file is complete; temporary files go away on SIGTERM; a write that fails (here a
// file-size limit standing in for a full disk) is an error, not a short file.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/output_file.h"
#include "tests/test_support.h"

namespace gloam {
namespace {

namespace fs = std::filesystem;

std::string PlanError(OutputSet& set, const std::string& path, const std::string& option) {
  try {
    set.Plan(path, option);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(OutputSet, RefusesInputsDuplicatesFoldersAndUnwritableFolders) {
  const fs::path dir = test::ScratchDir("output-set-plan");
  std::ofstream(dir / "scene.glb") << "x";
  OutputSet set;
  set.AddInput((dir / "scene.glb").string());
  EXPECT_NE(PlanError(set, (dir / "scene.glb").string(), "--out").find("is an input"), std::string::npos);
  EXPECT_NE(PlanError(set, (dir / "." / "scene.glb").string(), "--out").find("is an input"), std::string::npos);
  EXPECT_EQ(PlanError(set, (dir / "a.exr").string(), "--out"), "");
  EXPECT_NE(PlanError(set, (dir / "sub" / ".." / "a.exr").string(), "--stats").find("also the output of --out"),
            std::string::npos);
  EXPECT_NE(PlanError(set, dir.string(), "--png").find("is a folder"), std::string::npos);
  EXPECT_NE(PlanError(set, (dir / "scene.glb" / "x.json").string(), "--stats").find("not a folder"), std::string::npos);
  EXPECT_EQ(PlanError(set, (dir / "new" / "deeper" / "b.png").string(), "--png"), "");  // folders to be made
}

TEST(OutputSet, NothingLandsUntilEveryFileIsComplete) {
  const fs::path dir = test::ScratchDir("output-set-commit");
  {
    OutputSet set;
    set.Plan((dir / "a.txt").string(), "--a");
    set.Plan((dir / "b.txt").string(), "--b");
    WriteTextFile(set.Stage((dir / "a.txt").string()), "first");
    // b fails before it is written: the set is abandoned, a never appears, no temp remains.
  }
  EXPECT_FALSE(fs::exists(dir / "a.txt"));
  {
    OutputSet set;
    set.Plan((dir / "a.txt").string(), "--a");
    set.Plan((dir / "b.txt").string(), "--b");
    WriteTextFile(set.Stage((dir / "a.txt").string()), "first");
    WriteTextFile(set.Stage((dir / "b.txt").string()), "second");
    EXPECT_FALSE(fs::exists(dir / "a.txt"));
    set.Commit();
  }
  std::string a;
  std::getline(std::ifstream(dir / "a.txt"), a);
  EXPECT_EQ(a, "first");
  EXPECT_TRUE(fs::exists(dir / "b.txt"));
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2);  // no staged or temporary file left
}

TEST(OutputFile, SigtermRemovesTemporaryFiles) {
  const fs::path dir = test::ScratchDir("output-file-signal");
  const std::string temp = (dir / ".x.exr.tmp1").string();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    InstallOutputCleanup();
    std::ofstream(temp) << "partial";
    RegisterTempFile(temp);
    raise(SIGTERM);
    _exit(0);  // not reached
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM);
  EXPECT_FALSE(fs::exists(temp));
}

TEST(OutputFile, AFailedWriteIsAnErrorAndLeavesNoFile) {
  const fs::path dir = test::ScratchDir("output-file-full");
  const std::string path = (dir / "big.txt").string();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    InstallOutputCleanup();  // SIGXFSZ ignored: the write returns EFBIG
    const rlimit limit{4096, 4096};
    setrlimit(RLIMIT_FSIZE, &limit);
    try {
      WriteTextFile(path, std::string(1 << 20, 'x'));
    } catch (const InputError& e) {
      _exit(std::string(e.what()).find("write failed") != std::string::npos ? 7 : 8);
    }
    _exit(9);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 7);
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 0);  // neither the file nor its temporary
}

}  // namespace
}  // namespace gloam
