# The fuzz corpora and every past finding (fuzz/corpus/<target>/, fuzz/regressions/<target>/)
# replayed through the fuzz targets' own code (fuzz/targets.cc), without libFuzzer.
gloam_test(fuzz_replay_test
  SOURCES replay_test.cc ${PROJECT_SOURCE_DIR}/fuzz/targets.cc
  LIBS gloam_scene gloam_io gloam_lighting)
target_compile_definitions(fuzz_replay_test PRIVATE GLOAM_FUZZ_DIR="${PROJECT_SOURCE_DIR}/fuzz")
