# The lit frame end to end; bakes its GI volumes (Embree, through gloam_cli_bake).
gloam_test(frame_tests SOURCES frame_test.cc LIBS gloam_frame gloam_cli_bake gloam_io hwy::hwy TBB::tbb)
target_compile_definitions(frame_tests PRIVATE GLOAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
