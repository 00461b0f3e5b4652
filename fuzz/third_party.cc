// The fuzz build's own, instrumented copies of tinygltf 2.7 and tinyobjloader (Debian's headers,
// the same version and configuration as Debian's shared builds that every other build links:
// tinygltf with stb_image and stb_image_write from libstb, tinyobjloader in float). Linked as
// object files into the fuzz executables, their definitions take precedence over the shared
// libraries', so libFuzzer sees the parsers' coverage and ASan checks their memory accesses.
// A finding whose top frames are in here is a bug of tinygltf or tinyobjloader (see
// fuzz/README.md, "Findings").
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_INCLUDE_STB_IMAGE
#define TINYGLTF_NO_INCLUDE_STB_IMAGE_WRITE
#include <tiny_gltf.h>

#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>
