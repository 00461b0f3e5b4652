# Screen-space passes: read the G-buffer contract (core/) only, never raster/.
add_library(gloam_screenspace STATIC lsao.cc lsao_kernels.cc)
gloam_module(gloam_screenspace)
target_link_libraries(gloam_screenspace PUBLIC gloam_core gloam_simd PRIVATE TBB::tbb)
