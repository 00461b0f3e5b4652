add_library(gloam_simd STATIC simd.cc)
gloam_module(gloam_simd)
target_link_libraries(gloam_simd PUBLIC hwy::hwy)
