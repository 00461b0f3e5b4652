# Whole-scene render tests on the real scenes of ../shared (skipped when absent): golden checksums,
# physical sanity, the SIMD rasterizer against the scalar reference, thread-count determinism.
gloam_test(render_tests SOURCES render_scenes_test.cc LIBS gloam_raster gloam_scene TBB::tbb)
