# The lit frame: every pass in order, composed (frame.h). Links the passes; never Embree.
add_library(gloam_frame STATIC frame.cc)
gloam_module(gloam_frame)
target_link_libraries(gloam_frame PUBLIC gloam_raster gloam_lighting gloam_screenspace gloam_scene gloam_core PRIVATE TBB::tbb)
