// Checks of a glTF document's JSON that tinygltf does not make: it silently drops a negative or
// fractional byteOffset, byteLength, byteStride or count (leaving the field at its default), so
// a broken file would load with its data read from the wrong place. Run before tinygltf parses.
#pragma once
#include <cstddef>
#include <string>

namespace gloam {

// Throws InputError(path, ...) naming the object, its index and the field when one of
// buffers[].byteLength, bufferViews[].byteOffset/byteLength/byteStride, accessors[].byteOffset/
// count/bufferView, images[].bufferView, or a mesh primitive's indices/material/attributes is
// present but not a non-negative integer. Invalid JSON is left to tinygltf's message.
void CheckGltfIntegerFields(const char* json, size_t size, const std::string& path);

}  // namespace gloam
