add_library(gloam_cli STATIC options.cc)
gloam_module(gloam_cli)
target_link_libraries(gloam_cli PUBLIC gloam_scene gloam_simd gloam_raster gloam_screenspace)

# gloam compare: its own small library, so metrics_tests can call RunCompare without the renderer.
add_library(gloam_compare STATIC compare.cc)
gloam_module(gloam_compare)
target_link_libraries(gloam_compare PUBLIC gloam_metrics gloam_io gloam_lighting)

# The bake commands and the render's GI cache (Embree, through gloam_bake): also for the frame
# benchmarks, which bake the volumes they render.
add_library(gloam_cli_bake STATIC bake_cmd.cc bake_cache.cc light_options.cc)
gloam_module(gloam_cli_bake)
target_link_libraries(gloam_cli_bake PUBLIC gloam_bake gloam_reference gloam_lighting gloam_cli gloam_scene PRIVATE TBB::tbb)

add_executable(gloam gloam.cc reference_cmd.cc render_cmd.cc)
target_link_libraries(gloam PRIVATE gloam_frame gloam_cli_bake gloam_bake gloam_lighting gloam_compare gloam_cli gloam_screenspace gloam_raster gloam_scene gloam_io gloam_simd gloam_core gloam_reference
                                    gloam_warnings nlohmann_json::nlohmann_json TBB::tbb)
