add_executable(gloam_bench_frame bench_frame.cc)
target_link_libraries(gloam_bench_frame PRIVATE gloam_cli gloam_raster gloam_scene gloam_simd gloam_warnings
                                                nlohmann_json::nlohmann_json TBB::tbb)

add_executable(gloam_raster_bench raster_bench.cc)
target_link_libraries(gloam_raster_bench PRIVATE gloam_raster gloam_scene gloam_warnings benchmark::benchmark TBB::tbb)
target_compile_definitions(gloam_raster_bench PRIVATE GLOAM_SHARED_DEFAULT="${PROJECT_SOURCE_DIR}/../shared")

add_executable(gloam_reference_bench reference_bench.cc)
target_link_libraries(gloam_reference_bench PRIVATE gloam_reference gloam_scene gloam_warnings embree benchmark::benchmark TBB::tbb)
target_compile_definitions(gloam_reference_bench PRIVATE GLOAM_SHARED_DEFAULT="${PROJECT_SOURCE_DIR}/../shared")

add_executable(gloam_lsao_bench lsao_bench.cc)
target_link_libraries(gloam_lsao_bench PRIVATE gloam_screenspace gloam_raster gloam_scene gloam_warnings benchmark::benchmark TBB::tbb)
target_compile_definitions(gloam_lsao_bench PRIVATE GLOAM_SHARED_DEFAULT="${PROJECT_SOURCE_DIR}/../shared")

add_executable(gloam_bake_bench bake_bench.cc)
target_link_libraries(gloam_bake_bench PRIVATE gloam_bake gloam_reference gloam_scene gloam_warnings embree benchmark::benchmark TBB::tbb)
target_compile_definitions(gloam_bake_bench PRIVATE GLOAM_SHARED_DEFAULT="${PROJECT_SOURCE_DIR}/../shared")
