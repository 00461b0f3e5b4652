// The light options shared by `gloam reference` and `gloam bake`: the scene's sun, sky and
// emissive surfaces, changed or left out from the command line.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "apps/args.h"
#include "scene/scene.h"

namespace gloam::cli {

struct LightOptions {
  static constexpr size_t kMaxReflectors = 64;
  std::optional<vec3> sunDirection, sunRadiance;
  std::optional<double> sunDiameterDeg;
  std::optional<Sky> sky;
  bool noSun = false, noSky = false, noEmission = false, noAreaLights = false;
  std::vector<ReflectorLight> reflectors;  // --reflector, in the order given

  // Consumes the current option of `cursor` when it is a light option; false otherwise.
  bool Parse(ArgCursor& cursor);
  // The scene's lights with the options applied. Throws InputError when a sun option needs a
  // value the scene does not have.
  LightSetup Resolve(const Scene& scene) const;
  // Emissive instances and the name of the first one's material (for the sun-or-emitter note).
  static size_t CountEmissive(const Scene& scene, std::string* firstMaterial);
};

// The help lines of the options above, for the commands' usage texts.
extern const char* kLightOptionsHelp;

}  // namespace gloam::cli
