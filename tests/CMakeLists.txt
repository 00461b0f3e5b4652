# One GoogleTest executable per module. Tests that read ../shared (the real scenes) find it through
# GLOAM_SHARED_DIR (environment variable, else the folder beside the source tree) and skip with a
# message when it is absent.
include(GoogleTest)
set(GLOAM_SHARED_DEFAULT "${PROJECT_SOURCE_DIR}/../shared")

function(gloam_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES} ${PROJECT_SOURCE_DIR}/tests/test_main.cc)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest gloam_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE GLOAM_SHARED_DEFAULT="${GLOAM_SHARED_DEFAULT}"
                                             GLOAM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

add_subdirectory(core)
add_subdirectory(scene)
add_subdirectory(io)
add_subdirectory(metrics)
add_subdirectory(raster)
add_subdirectory(cli)
add_subdirectory(reference)
add_subdirectory(screenspace)
add_subdirectory(lighting)
add_subdirectory(render)
add_subdirectory(frame)
add_subdirectory(fuzz)
