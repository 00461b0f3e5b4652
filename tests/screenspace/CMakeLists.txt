gloam_test(screenspace_tests SOURCES lsao_test.cc LIBS gloam_screenspace gloam_raster gloam_scene TBB::tbb)
