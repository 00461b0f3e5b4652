# Metrics and heat maps against hand-computed values, and gloam compare (RunCompare) on EXRs the
# tests write. The PNGs are read back with OpenImageIO directly.
gloam_test(metrics_tests SOURCES metrics_test.cc heatmap_test.cc compare_test.cc
           LIBS gloam_compare gloam_metrics gloam_io OpenImageIO::OpenImageIO)
