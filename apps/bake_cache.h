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
//   again. A partial folder whose process no longer runs (a bake killed by SIGTERM, SIGKILL or
//   the OOM killer) is removed by the next cache bake.
// - The cache bakes with kCacheBakeDirections path samples per data point, 4x gloam bake's
//   default: in a lit frame the volume's noise shows as blotches on walls at 256 (the room
//   bakes in about 1.5 s; San Miguel in about 2 minutes, once).
// Thread safety: call from one thread (it bakes with oneTBB).
#pragma once
#include <cstdint>
#include <string>

#include "lighting/bake/bake.h"
#include "scene/scene.h"

namespace gloam::cli {

constexpr int kCacheBakeDirections = 1024;
// The settings the cache bakes with: BakeSettings' defaults but kCacheBakeDirections.
BakeSettings CacheBakeSettings();

std::string DefaultCacheRoot();
uint64_t BakeKey(const Scene& scene, const LightSetup& lights, const BakeSettings& settings);

// Removes the KEY.partial-PID folders in `giRoot` (ROOT/gi) whose process no longer runs (a signal
// handler cannot remove a folder safely, and SIGKILL runs none); a live PID's folder is another
// render baking now and is left alone. CachedBake calls it before it bakes.
void RemoveAbandonedPartials(const std::string& giRoot);

// The folder of the scene's cached volume, baked first when it is not complete (progress on
// stderr unless quiet; `baked` says whether it was). Throws InputError when it cannot be made.
std::string CachedBake(const Scene& scene, const LightSetup& lights, const BakeSettings& settings,
                       const std::string& cacheRoot, bool quiet, bool* baked);

}  // namespace gloam::cli
