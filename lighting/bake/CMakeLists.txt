# The GI baker: the only lighting code that links Embree (through gloam_reference).
add_library(gloam_bake STATIC bake.cc)
gloam_module(gloam_bake)
target_link_libraries(gloam_bake PUBLIC gloam_lighting gloam_reference gloam_scene PRIVATE TBB::tbb)
