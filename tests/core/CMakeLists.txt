gloam_test(core_tests SOURCES core_test.cc simd_test.cc output_file_test.cc LIBS gloam_core gloam_simd hwy::hwy)
