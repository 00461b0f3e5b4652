// The GI bake (technique.md §1.1, §2.1-2.3): per 128 m world cell, the voxel tree's topology
// (tree_build.h) and every data point's payload, traced with Embree (reference/transport.h), into
// one cell file (gi_file.h). The per-frame renderer reads the files and never links this module.
//
// What a data point stores, from `directions` path samples over the sphere around its centre
// (a spherical Fibonacci set, stratified in y, turned by a hash of the point's world lattice
// coordinates: a cell bakes the same values alone or with its neighbours, on any number of
// threads):
// - L1 SH projections (technique.md §2.3's conventions) of the incident radiance: LocalIrr =
//   emission (seen directly with BakeSettings::emissiveDirect but the area lights', and after
//   >= 1 bounce), the punctual lights after >= 1 bounce (their direct light is the frame's),
//   plus the bake-only reflector lights (LightSetup::reflectors) in full: their bounced light sampled with the rest,
//   their direct light at the point added exactly (intensity / r^2 times the SH basis in the
//   light's direction, when the point sees the light);
//   SunTransport = sunlight after >= 1 bounce for a white sun of unit illuminance, per sun
//   keyframe (BakeSettings::sunKeyframes; by default one, time 0, the scene's sun direction);
//   SkyTransport = the 4x4 matrix per channel from the sky's SH coefficients (column) to the
//   point's incident radiance SH (row), direct and bounced.
// - Values beyond binary16's range (65504) are clamped and counted (BakeCellStats::clamped).
// - Only what the scene has: no emissive surfaces and no reflector lights, no LocalIrr; no sun, no SunTransport; no sky,
//   no SkyTransport.
// - Clearance: the distance from the point's lattice centre to the first surface along each of
//   +-x, +-y, +-z, capped at its voxel size (the lookup's leak test, gi_lookup.h); 0 for a
//   point inside geometry (moved or filled: its value stands for a place beside the solid), so
//   the lookup sees it only within the fade distance of its centre.
// - Inside geometry: a point whose first hits along `insideRays` directions are back faces more
//   than `insideFraction` of the time lies inside an object. It moves to the first free point
//   among its 26 neighbour directions at s/4, then s/2 (s its voxel size), in a fixed order; if
//   none is free it is filled, after tracing, with the mean of its valid 26 neighbours of the
//   same level, or else its parent's value (levels filled coarse to fine).
// Thread safety: BakeCell uses oneTBB; the scene and tracer are shared read-only.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lighting/gi_file.h"
#include "lighting/tree_build.h"
#include "reference/pathtrace.h"
#include "scene/scene.h"

namespace gloam {

struct BakeSettings {
  int directions = 256;  // path samples per data point
  int insideRays = 64;
  // Clearance (gi_lookup.h): 6 rays per data point along the axes from its lattice centre,
  // capped at its voxel size. Off: the lookup uses QB's geometry weights alone.
  bool clearance = true;
  float insideFraction = 0.3f;
  // Emissive surfaces seen directly from the point go into LocalIrr too, so the frame shows
  // their direct light through the volume, except the area lights' (scene/lights.h IsAreaLight)
  // when LightSetup::areaLights: the frame draws those analytically, and the cell says so
  // (kGiFlagAreaLightsApart). Off: LocalIrr holds every emitter's light after >= 1 bounce only
  // (the split of technique.md §2.3).
  bool emissiveDirect = true;
  PathDefinition path;   // bounce cap and roulette of the references
  TreeBuildSettings tree;
  // Sun keyframes along the scene's sun path (time, direction to the sun), times increasing, at
  // most 8: SunTransport holds one transport per keyframe and the renderer interpolates between
  // them in time (gi_relight.h). Empty: one keyframe at time 0 in the scene's sun direction.
  // Each keyframe's paths use the same random numbers, so a keyframe equals a one-keyframe
  // bake in its direction, bit for bit.
  std::vector<std::pair<float, vec3>> sunKeyframes;
};

struct BakeCellStats {
  ivec3 key{0};
  uint32_t nodes = 0, leaves = 0;
  uint32_t moved = 0, filled = 0;  // data points inside geometry: moved out, filled from neighbours
  uint64_t clamped = 0;            // payload values beyond binary16's range (65504), clamped
  uint64_t rays = 0;
  double treeMs = 0, traceMs = 0;
  uint64_t bytes = 0;
  uint32_t components = 0;
};

// The world-space triangles of the scene's instances (3 vertices each), for the tree build.
std::vector<vec3> SceneTriangleSoup(const Scene& scene);
// The keys of every cell within 2.25 m of a triangle (the cells whose trees can hold refined
// data points), in z, y, x order.
// At most kMaxBakeCells distinct cells: a scene that spans more is an InputError naming
// `sceneName` (and the triangle, when one alone does) (100,000 cells of 128 m cover a 40 km x
// 40 km world 1 cell deep). Any number of triangles may share the cells.
constexpr int kMaxBakeCells = 100000;
std::vector<ivec3> SceneCells(const std::vector<vec3>& soup, const std::string& sceneName = "the scene");

class EmbreeScene;

// One cell's buffer. `progress` gets the fraction of the cell's data points traced.
// bakeKey is stamped into the cell's header (GiCellHeader::bakeKey: what it was baked from).
CellBuffer BakeCell(const EmbreeScene& scene, const std::vector<vec3>& soup, const LightSetup& lights, ivec3 key,
                    const BakeSettings& settings, BakeCellStats* stats,
                    const std::function<void(double)>& progress = {}, uint64_t bakeKey = 0);

}  // namespace gloam
