// The GI volume `gloam render` bakes for itself when no --gi DIR is given: one folder per (scene
// content, bake settings, lights the bake reads), under the cache root, reused by every later
// render of the same inputs.
//
// - Key: a 64-bit hash of every byte the bake reads (mesh streams, materials, textures, instance
//   transforms; the sun's direction and disc, whether there is a sky, the emission switch, the
//   punctual and reflector lights; the bake settings; the cell format version). The sun's and
//   sky's colours are not in it: the volume is relit, not re-baked, for another colour.
// - Folder: ROOT/gi/<16 hex digits>, ROOT = $GLOAM_CACHE, else $XDG_CACHE_HOME/gloam, else
//   $HOME/.cache/gloam. A bake writes its cells and then the file `complete` into a folder of
//   its own (KEY.partial-PID), renamed to KEY when done; a folder without `complete` is baked
//   again.
// Thread safety: call from one thread (it bakes with oneTBB).
#pragma once
#include <cstdint>
#include <string>

#include "lighting/bake/bake.h"
#include "scene/scene.h"

namespace gloam::cli {

std::string DefaultCacheRoot();
uint64_t BakeKey(const Scene& scene, const LightSetup& lights, const BakeSettings& settings);

// The folder of the scene's cached volume, baked first when it is not complete (progress on
// stderr unless quiet; `baked` says whether it was). Throws InputError when it cannot be made.
std::string CachedBake(const Scene& scene, const LightSetup& lights, const BakeSettings& settings,
                       const std::string& cacheRoot, bool quiet, bool* baked);

}  // namespace gloam::cli
