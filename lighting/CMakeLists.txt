# The GI voxel tree: topology build, the cell file format and validator, scalar lookup and
# seamless interpolation. Links gloam_core only (no Embree, raster or scene).
add_library(gloam_lighting STATIC tree_build.cc gi_file.cc gi_lookup.cc)
gloam_module(gloam_lighting)
target_link_libraries(gloam_lighting PUBLIC gloam_core)
