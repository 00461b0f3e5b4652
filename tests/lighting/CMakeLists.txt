gloam_test(gloam_lighting_test
  SOURCES voxel_tree_test.cc half_test.cc tree_build_test.cc gi_file_test.cc gi_lookup_test.cc
          real_scene_test.cc gi_runtime_test.cc display_test.cc
  LIBS gloam_lighting gloam_scene gloam_raster hwy::hwy TBB::tbb)  # scene, raster: real scenes and the room

# The bake links Embree (through gloam_bake): its own executable, so the runtime tests do not.
gloam_test(gloam_bake_test SOURCES bake_test.cc LIBS gloam_bake gloam_reference gloam_scene TBB::tbb)
