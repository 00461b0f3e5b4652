# INTERFACE targets carrying Gloam's compile flags, so no global flags leak into dependencies.
#
# gloam_determinism: the flags that make float results identical on every SIMD target and thread
# count. -ffp-contract=off stops GCC fusing a*b+c into FMA (which Highway's AVX2/AVX3 intrinsics
# would otherwise allow); no -ffast-math; SSSE3 is not compiled (AVX3, AVX2, SSE4 and the
# portable fallback are: EMU128, or HWY_SCALAR where Highway 1.0.3 deems EMU128 broken, GCC < 12.3).
add_library(gloam_determinism INTERFACE)
target_compile_options(gloam_determinism INTERFACE -ffp-contract=off -fno-fast-math -fno-finite-math-only)
# The sanitizer preset compiles two of them (AVX2 and the fallback): a kernel's memory accesses
# differ by vector width, not by instruction set, and each target more costs minutes of
# instrumented compilation on CI's 2 cores.
set(GLOAM_HWY_DISABLED_TARGETS "HWY_SSSE3" CACHE STRING "Highway targets not compiled (HWY_DISABLED_TARGETS)")
target_compile_definitions(gloam_determinism INTERFACE HWY_DISABLED_TARGETS=${GLOAM_HWY_DISABLED_TARGETS})

add_library(gloam_warnings INTERFACE)
target_compile_options(gloam_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)

if(GLOAM_SANITIZE)
  string(REPLACE ";" "," _gloam_san "${GLOAM_SANITIZE}")
  add_compile_options(-fsanitize=${_gloam_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_gloam_san})
endif()

find_program(GLOAM_CCACHE ccache)
if(GLOAM_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${GLOAM_CCACHE})
endif()

# Every Gloam library links both.
function(gloam_module target)
  target_link_libraries(${target} PUBLIC gloam_determinism PRIVATE gloam_warnings)
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()
