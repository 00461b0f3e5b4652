gloam_test(cli_tests SOURCES cli_test.cc LIBS gloam_io gloam_core)
add_dependencies(cli_tests gloam)
target_compile_definitions(cli_tests PRIVATE GLOAM_EXE="$<TARGET_FILE:gloam>" GLOAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
