# The tests read files back with OpenEXR and OpenImageIO directly, independently of gloam_io's
# readers, to check what is really in the files.
gloam_test(io_tests SOURCES exr_test.cc png_test.cc LIBS gloam_io OpenEXR::OpenEXR OpenImageIO::OpenImageIO)
