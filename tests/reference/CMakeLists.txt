gloam_test(reference_tests SOURCES reference_test.cc pathtrace_test.cc real_scenes_test.cc LIBS gloam_reference gloam_raster gloam_scene TBB::tbb)
