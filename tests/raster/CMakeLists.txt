gloam_test(raster_tests SOURCES raster_test.cc coverage_test.cc LIBS gloam_raster gloam_scene gloam_simd TBB::tbb hwy::hwy)
