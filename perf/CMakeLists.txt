add_executable(gloam_bench_frame bench_frame.cc)
target_link_libraries(gloam_bench_frame PRIVATE gloam_cli gloam_frame gloam_raster gloam_scene gloam_simd gloam_warnings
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

# GI lookup benchmark. The OpenVDB / NanoVDB peers are optional (Debian libopenvdb-dev
# libnanovdb-dev libboost-dev): without them the benchmark builds and skips the peers.
find_path(GLOAM_OPENVDB_INCLUDE openvdb/openvdb.h)
find_path(GLOAM_NANOVDB_INCLUDE nanovdb/NanoVDB.h)
find_path(GLOAM_BOOST_INCLUDE boost/version.hpp)
find_library(GLOAM_OPENVDB_LIB openvdb)
find_library(GLOAM_IMATH_LIB NAMES Imath-3_1 Imath)
add_executable(gloam_gi_bench gi_bench.cc)
target_link_libraries(gloam_gi_bench PRIVATE gloam_lighting gloam_raster gloam_scene gloam_warnings benchmark::benchmark TBB::tbb)
target_include_directories(gloam_gi_bench PRIVATE ${PROJECT_SOURCE_DIR})
if(GLOAM_OPENVDB_INCLUDE AND GLOAM_NANOVDB_INCLUDE AND GLOAM_BOOST_INCLUDE AND GLOAM_OPENVDB_LIB AND GLOAM_IMATH_LIB)
  message(STATUS "gloam_gi_bench: OpenVDB and NanoVDB peers on")
  target_compile_definitions(gloam_gi_bench PRIVATE GLOAM_HAVE_VDB)
  target_link_libraries(gloam_gi_bench PRIVATE ${GLOAM_OPENVDB_LIB} ${GLOAM_IMATH_LIB})
else()
  message(STATUS "gloam_gi_bench: OpenVDB/NanoVDB not found, peers skipped")
endif()

# The GI volume's error split (SH truncation against the path tracer, seams): a tool, not a test.
add_executable(gloam_gi_accuracy gi_accuracy.cc)
target_include_directories(gloam_gi_accuracy PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(gloam_gi_accuracy PRIVATE gloam_cli_bake gloam_cli gloam_lighting gloam_reference gloam_scene gloam_warnings TBB::tbb)

# Prints lighting/dfg_table.inc (the split-sum table of lighting/dfg.h).
add_executable(gloam_dfg_table dfg_table.cc)
target_link_libraries(gloam_dfg_table PRIVATE gloam_lighting gloam_warnings)

# The lit frame, pass by pass (FrameRenderer): the built-in room and San Miguel at 1280x720.
add_executable(gloam_frame_bench frame_bench.cc)
target_link_libraries(gloam_frame_bench PRIVATE gloam_frame gloam_cli_bake gloam_scene gloam_warnings benchmark::benchmark TBB::tbb)
target_compile_definitions(gloam_frame_bench PRIVATE GLOAM_SHARED_DEFAULT="${PROJECT_SOURCE_DIR}/../shared")
