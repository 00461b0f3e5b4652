// `gloam bake` (the GI volume's cells, Embree) and `gloam info` (a cell file's header, counts and
// memory by level, validated).
#pragma once
#include <string>
#include <vector>

#include "lighting/bake/bake.h"
#include "scene/scene.h"

namespace gloam::cli {
// Bakes `cells` (empty: every cell the scene's geometry touches) into outDir (created), one
// validated file a cell, with a progress bar on stderr unless quiet. Throws InputError.
// Resumable: the folder's manifest (lighting/gi_atlas.h) is written first, incomplete; a cell
// whose file is valid and carries this bake's key (BakeKey: the scene, lights and settings) is
// kept, not baked again, unless `force`; the manifest is marked complete when every cell of the
// scene is there. So a bake killed halfway, run again, bakes only what is missing.
void BakeScene(const Scene& scene, const LightSetup& lights, const BakeSettings& settings, std::vector<ivec3> cells,
               const std::string& outDir, bool quiet, bool force = false);
// Whether the lights give the bake anything to store.
bool HasBakeableLight(const Scene& scene, const LightSetup& lights);

// Throw InputError for bad options or input; return the exit status otherwise.
int RunBake(const std::vector<std::string>& args);
int RunInfo(const std::vector<std::string>& args);
}  // namespace gloam::cli
