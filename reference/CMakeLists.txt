# The only Embree consumer besides the future baker: the renderer never links it.
add_library(gloam_reference STATIC reference.cc pathtrace.cc transport.cc)
gloam_module(gloam_reference)
target_link_libraries(gloam_reference PUBLIC gloam_core gloam_scene PRIVATE gloam_raster embree TBB::tbb)
