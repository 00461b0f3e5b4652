// The bake manifest's text (gi_manifest.h).
#include "lighting/gi_manifest.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "lighting/gi_file.h"

namespace gloam {

void WriteGiManifest(const std::string& directory, const GiBakeManifest& m) {
  char key[17], scene[17];
  std::snprintf(key, sizeof key, "%016llx", (unsigned long long)m.key);
  std::snprintf(scene, sizeof scene, "%016llx", (unsigned long long)m.sceneKey);
  std::string text = "gloam-gi-bake 2\nkey " + std::string(key) + "\nscene " + scene + "\ncomplete " +
                     (m.complete ? "1" : "0") + "\ncells " + std::to_string(m.cells.size()) + "\n";
  for (const ivec3& c : m.cells) text += std::to_string(c.x) + " " + std::to_string(c.y) + " " + std::to_string(c.z) + "\n";
  WriteTextFile((std::filesystem::path(directory) / kGiManifestName).string(), text);
}

bool ReadGiManifest(const std::string& directory, GiBakeManifest* m) {
  const std::string path = (std::filesystem::path(directory) / kGiManifestName).string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return false;
  const std::vector<unsigned char> bytes = ReadInputFile(path);
  std::istringstream in(std::string(bytes.begin(), bytes.end()));
  std::string magic, word, keyHex;
  int version = 0, complete = -1;
  long long count = -1;
  in >> magic >> version;
  if (magic != "gloam-gi-bake" || (version != 1 && version != 2))
    throw InputError(path, "not a bake manifest of version 1 or 2");
  auto hex = [](const std::string& t) { return t.size() == 16 && t.find_first_not_of("0123456789abcdef") == std::string::npos; };
  if (!(in >> word >> keyHex) || word != "key" || !hex(keyHex))
    throw InputError(path, "malformed: expected \"key\" and 16 hex digits");
  m->sceneKey = 0;
  if (version == 2) {
    std::string sceneHex;
    if (!(in >> word >> sceneHex) || word != "scene" || !hex(sceneHex))
      throw InputError(path, "malformed: expected \"scene\" and 16 hex digits");
    m->sceneKey = std::stoull(sceneHex, nullptr, 16);
  }
  if (!(in >> word >> complete) || word != "complete" || (complete != 0 && complete != 1))
    throw InputError(path, "malformed: expected \"complete 0\" or \"complete 1\"");
  if (!(in >> word >> count) || word != "cells" || count < 0 || count > 1 << 20)
    throw InputError(path, "malformed: expected \"cells N\" with N from 0 to 2^20");
  m->key = std::stoull(keyHex, nullptr, 16);
  m->complete = complete == 1;
  m->cells.clear();
  for (long long i = 0; i < count; ++i) {
    ivec3 k;
    if (!(in >> k.x >> k.y >> k.z)) throw InputError(path, "malformed: cell " + std::to_string(i) + " of " + std::to_string(count));
    m->cells.push_back(k);
  }
  if (in >> word) throw InputError(path, "malformed: more than the " + std::to_string(count) + " cells it announces");
  std::sort(m->cells.begin(), m->cells.end(), CellKeyLess);
  for (size_t i = 1; i < m->cells.size(); ++i)
    if (m->cells[i] == m->cells[i - 1])
      throw InputError(path, "malformed: cell " + std::to_string(m->cells[i].x) + " " + std::to_string(m->cells[i].y) +
                                 " " + std::to_string(m->cells[i].z) + " is listed twice");
  return true;
}

}  // namespace gloam
