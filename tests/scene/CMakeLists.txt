find_package(ZLIB REQUIRED)  # input_rules_test writes a large PNG
# Scene loaders and utilities. The loader tests write their own files into the build tree
# (ScratchDir); real_scenes_test.cc reads ../shared/scenes and skips when it is absent.
gloam_test(scene_tests
  SOURCES scene_utils_test.cc gltf_test.cc obj_test.cc cameras_json_test.cc real_scenes_test.cc input_rules_test.cc
  LIBS gloam_scene nlohmann_json::nlohmann_json ${GLOAM_STB_LIBRARY} ZLIB::ZLIB)
