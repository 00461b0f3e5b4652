add_library(gloam_core STATIC camera.cc color.cc input_file.cc output_file.cc timing.cc trace.cc)
gloam_module(gloam_core)
target_link_libraries(gloam_core PUBLIC glm::glm TBB::tbb)
