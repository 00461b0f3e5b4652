# libFuzzer targets (fuzz/README.md). Added by the top-level CMakeLists only with GLOAM_FUZZ=ON,
# which the `fuzz` preset sets together with clang and
# GLOAM_SANITIZE=fuzzer-no-link;address;undefined, so every library is compiled with coverage
# instrumentation and the sanitizers (cmake/GloamFlags.cmake); the executables here add
# -fsanitize=fuzzer (libFuzzer's main). Only what the targets need is built (build preset `fuzz`).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GLOAM_FUZZ needs clang with libFuzzer: cmake --preset fuzz")
endif()

# The GI cell file and lookup alone (gloam_lighting would also build every Highway kernel).
add_library(gloam_fuzz_gi STATIC ${PROJECT_SOURCE_DIR}/lighting/gi_file.cc ${PROJECT_SOURCE_DIR}/lighting/gi_manifest.cc
  ${PROJECT_SOURCE_DIR}/lighting/gi_lookup.cc)
gloam_module(gloam_fuzz_gi)
target_link_libraries(gloam_fuzz_gi PUBLIC gloam_core)

# Instrumented tinygltf and tinyobjloader (third_party.cc), linked as objects so they take
# precedence over Debian's shared builds.
find_library(GLOAM_FUZZ_STB_LIBRARY stb REQUIRED)
add_library(gloam_fuzz_third_party OBJECT third_party.cc)
target_link_libraries(gloam_fuzz_third_party PRIVATE nlohmann_json::nlohmann_json)

add_library(gloam_fuzz_targets STATIC targets.cc)
gloam_module(gloam_fuzz_targets)
target_link_libraries(gloam_fuzz_targets PUBLIC gloam_scene gloam_io gloam_fuzz_gi)

set(GLOAM_FUZZ_TARGETS gltf obj cameras gi_cell gi_file gi_manifest exr)
set(_all "")
foreach(t IN LISTS GLOAM_FUZZ_TARGETS)
  add_executable(gloam_fuzz_${t} fuzz_main.cc)
  target_compile_definitions(gloam_fuzz_${t} PRIVATE GLOAM_FUZZ_TARGET=${t})
  target_include_directories(gloam_fuzz_${t} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(gloam_fuzz_${t} PRIVATE gloam_fuzz_targets gloam_fuzz_third_party ${GLOAM_FUZZ_STB_LIBRARY}
                                                gloam_warnings)
  target_link_options(gloam_fuzz_${t} PRIVATE -fsanitize=fuzzer)
  list(APPEND _all gloam_fuzz_${t})
endforeach()

# Small valid GI cells for the corpus (fuzz/make_seeds.sh).
add_executable(gloam_fuzz_gi_seeds make_gi_seeds.cc)
target_link_libraries(gloam_fuzz_gi_seeds PRIVATE gloam_fuzz_gi gloam_warnings)

add_custom_target(gloam_fuzz DEPENDS ${_all} gloam_fuzz_gi_seeds)
