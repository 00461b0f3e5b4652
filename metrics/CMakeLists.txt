# Image metrics (RMSE, MAE, relMSE, PSNR, SSIM, max error) and error heat maps (PNG through gloam_io).
add_library(gloam_metrics STATIC metrics.cc heatmap.cc)
gloam_module(gloam_metrics)
target_link_libraries(gloam_metrics PUBLIC gloam_core PRIVATE gloam_io)
