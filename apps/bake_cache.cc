#include "apps/bake_cache.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <type_traits>
#include <vector>

#include "apps/bake_cmd.h"
#include "core/error.h"
#include "core/hash.h"
#include "lighting/gi_file.h"

namespace gloam::cli {

BakeSettings CacheBakeSettings() {
  BakeSettings s;
  s.directions = kCacheBakeDirections;
  return s;
}

std::string DefaultCacheRoot() {
  if (const char* e = std::getenv("GLOAM_CACHE"); e && *e) return e;
  if (const char* e = std::getenv("XDG_CACHE_HOME"); e && *e) return std::string(e) + "/gloam";
  if (const char* e = std::getenv("HOME"); e && *e) return std::string(e) + "/.cache/gloam";
  return "out/cache";
}

uint64_t BakeKey(const Scene& scene, const LightSetup& lights, const BakeSettings& settings) {
  Hasher k;
  k.Value(kGiFormatVersion);
  k.String("gloam bake 1");  // bump when the bake's estimator changes
  for (const Mesh& m : scene.meshes) {
    for (const auto* v : {&m.px, &m.py, &m.pz, &m.nx, &m.ny, &m.nz, &m.u, &m.v, &m.cr, &m.cg, &m.cb}) k.Vector(*v);
    k.Vector(m.indices);
    k.Value(m.material);
  }
  for (const Material& m : scene.materials) {
    k.Value(m.baseColorFactor);
    k.Value(m.baseColorTexture);
    k.Value(m.metallic);
    k.Value(m.roughness);
    k.Value(m.emissive);
    k.Value(m.alphaMode);
    k.Value(m.alphaCutoff);
    k.Value(m.doubleSided);
  }
  for (const Texture& t : scene.textures) {
    k.Value(t.srgb);
    k.Value(t.wrapS);
    k.Value(t.wrapT);
    for (const TextureMip& mip : t.mips) {
      k.Value(mip.width);
      k.Value(mip.height);
      k.Vector(mip.texels);
    }
  }
  for (const Instance& in : scene.instances) {
    k.Value(in.mesh);
    k.Value(in.worldFromObject);
  }
  k.Value(bool(lights.sun));
  if (lights.sun) {
    k.Value(lights.sun->directionToSun);
    k.Value(lights.sun->angularDiameterRadians);
  }
  k.Value(bool(lights.sky));
  k.Value(lights.emission);
  k.Value(lights.areaLights);
  for (const PunctualLight& l : lights.punctual) {
    k.Value(l.type);
    k.Value(l.position);
    k.Value(l.direction);
    k.Value(l.intensity);
    k.Value(l.range);
    k.Value(l.innerConeAngle);
    k.Value(l.outerConeAngle);
  }
  k.Vector(lights.reflectors);
  k.Value(settings.directions);
  k.Value(settings.insideRays);
  k.Value(settings.clearance);
  k.Value(settings.insideFraction);
  k.Value(settings.emissiveDirect);
  k.Value(settings.path.maxBounces);
  k.Value(settings.path.rouletteAfter);
  k.Value(settings.path.lambert);
  k.Value(settings.tree.delta1);
  k.Value(settings.tree.delta2);
  k.Value(settings.tree.budget);
  k.Value(settings.tree.marginLayers);
  k.Value(uint64_t(settings.sunKeyframes.size()));
  for (const auto& [t, d] : settings.sunKeyframes) {
    k.Value(t);
    k.Value(d);
  }
  return k.h;
}

void RemoveAbandonedPartials(const std::string& giRoot) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(giRoot, ec)) {
    const std::string name = entry.path().filename().string();
    const size_t at = name.rfind(".partial-");
    if (at == std::string::npos) continue;
    const std::string digits = name.substr(at + 9);
    if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::strtol(digits.c_str(), nullptr, 10);
    if (pid <= 0 || pid == long(::getpid())) continue;
    if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to ask
    std::error_code rec;
    std::filesystem::remove_all(entry.path(), rec);
  }
}

std::string CachedBake(const Scene& scene, const LightSetup& lights, const BakeSettings& settings,
                       const std::string& cacheRoot, bool quiet, bool* baked) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", (unsigned long long)BakeKey(scene, lights, settings));
  const std::filesystem::path dir = std::filesystem::path(cacheRoot) / "gi" / hex;
  *baked = false;
  if (std::filesystem::exists(dir / "complete")) return dir.string();
  // Baked into a folder of this process's own, then renamed into place: a render killed midway
  // leaves no half volume under the key, and two renders baking at once both end with one.
  std::error_code ec;
  RemoveAbandonedPartials(dir.parent_path().string());
  const std::filesystem::path partial = dir.string() + ".partial-" + std::to_string(::getpid());
  std::filesystem::remove_all(partial, ec);
  std::filesystem::create_directories(partial, ec);
  if (!std::filesystem::is_directory(partial))
    throw InputError(partial.string(), "cannot create the GI cache folder (set GLOAM_CACHE to a writable folder)");
  if (!quiet) std::fprintf(stderr, "GI volume: baking %s into %s (once; later renders reuse it)\n", scene.name.c_str(), dir.c_str());
  try {
    BakeScene(scene, lights, settings, {}, partial.string(), quiet);
    std::ofstream(partial / "complete") << "baked by gloam render\n";
    if (!std::filesystem::exists(partial / "complete"))
      throw InputError((partial / "complete").string(), "cannot write the GI cache's marker");
  } catch (...) {
    std::filesystem::remove_all(partial, ec);
    throw;
  }
  if (!std::filesystem::exists(dir / "complete")) std::filesystem::remove_all(dir, ec);  // an old partial one
  std::filesystem::rename(partial, dir, ec);
  if (ec) {
    std::filesystem::remove_all(partial, ec);  // another render finished first
    if (!std::filesystem::exists(dir / "complete")) throw InputError(dir.string(), "cannot move the baked GI volume into the cache");
  }
  *baked = true;
  return dir.string();
}

}  // namespace gloam::cli
