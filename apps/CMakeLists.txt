add_library(gloam_cli STATIC options.cc)
gloam_module(gloam_cli)
target_link_libraries(gloam_cli PUBLIC gloam_scene gloam_simd gloam_raster gloam_screenspace)

# gloam compare: its own small library, so metrics_tests can call RunCompare without the renderer.
add_library(gloam_compare STATIC compare.cc)
gloam_module(gloam_compare)
target_link_libraries(gloam_compare PUBLIC gloam_metrics gloam_io)

add_executable(gloam gloam.cc reference_cmd.cc light_options.cc bake_cmd.cc gi_render.cc)
target_link_libraries(gloam PRIVATE gloam_bake gloam_lighting gloam_compare gloam_cli gloam_screenspace gloam_raster gloam_scene gloam_io gloam_simd gloam_core gloam_reference
                                    gloam_warnings nlohmann_json::nlohmann_json TBB::tbb)
