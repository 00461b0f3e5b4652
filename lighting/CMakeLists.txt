# The GI voxel tree: topology build, the cell file format and validator, scalar lookup and
# seamless interpolation, relighting, the irradiance samplers (scalar and Highway), the world
# atlas and the per-pixel GI pass. Links gloam_core and gloam_simd only (no Embree, raster or scene).
add_library(gloam_lighting STATIC tree_build.cc gi_file.cc gi_manifest.cc gi_lookup.cc gi_relight.cc gi_irradiance.cc gi_atlas.cc
                                  gi_pass.cc gi_kernels.cc shadow.cc shadow_kernels.cc dfg.cc shade.cc shade_kernels.cc tonemap.cc tonemap_kernels.cc)
gloam_module(gloam_lighting)
target_link_libraries(gloam_lighting PUBLIC gloam_core gloam_simd PRIVATE TBB::tbb)
