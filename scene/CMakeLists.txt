add_library(gloam_scene STATIC scene.cc load.cc load_gltf.cc gltf_json_check.cc load_obj.cc cameras_json.cc builtin.cc)
gloam_module(gloam_scene)
# Debian's libstb-dev ships stb_image compiled (libstb.so): the loaders decode textures with it
# and include <stb/stb_image.h> without STB_IMAGE_IMPLEMENTATION.
find_library(GLOAM_STB_LIBRARY stb REQUIRED)
target_link_libraries(gloam_scene PUBLIC gloam_core PRIVATE TinyGLTF::TinyGLTF tinyobjloader::tinyobjloader nlohmann_json::nlohmann_json ${GLOAM_STB_LIBRARY})
