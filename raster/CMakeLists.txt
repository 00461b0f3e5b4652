add_library(gloam_raster STATIC raster.cc raster_ref.cc setup.cc kernels.cc)
gloam_module(gloam_raster)
target_link_libraries(gloam_raster PUBLIC gloam_core gloam_scene gloam_simd TBB::tbb)
