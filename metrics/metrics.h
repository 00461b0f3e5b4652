// Image metrics: the error of a test image against a reference, over one channel or a group of
// channels (an EXR layer such as "albedo" = albedo.R/G/B), optionally under a mask.
//
// Definitions. A *sample* is one channel of one pixel; d = test - reference.
// - A pixel is *counted* when it is selected by the mask (no mask: every pixel) and every channel
//   of both images is finite there. Selected pixels where some channel of either image is NaN or
//   +-inf are not counted: they are reported in `nonFinite` and excluded from every statistic
//   (means, peak, max, SSIM windows). So all channels are measured over the same pixels.
// - MSE    = mean over counted samples of d^2;  RMSE = sqrt(MSE).
// - MAE    = mean over counted samples of |d|.
// - relMSE = mean over counted samples of d^2 / (r^2 + 0.01)   (r = reference value).
// - peak   = the reference's largest value over the counted samples, or 1 when that is <= 0.
// - PSNR   = 10 log10(peak^2 / MSE) in dB; +infinity when MSE == 0 (identical counted samples).
// - max error = the largest |d| over counted samples and where it is (x, y, channel index). Ties
//   keep the first in raster order (rows top to bottom, x left to right, then channel order).
// - fraction over 0.5 = the share of counted pixels where some channel's |d| > 0.5 (for
//   visibilities in [0, 1]: pixels lit where they should be dark, or dark where lit).
// - SSIM (Wang et al. 2004, the 8 x 8 uniform-window variant):
//     * windows are 8 x 8 (min(8, width) x min(8, height) on smaller images), placed with stride
//       4 from (0, 0); when the last window of a row or column does not reach the image's edge
//       one more window is placed flush with that edge, so every pixel is in some window;
//     * a window is used when at least half of its pixels are counted; its statistics are taken
//       over its counted pixels only, uniform weights, population moments (divide by n):
//       SSIM_w = (2 mx my + C1)(2 sxy + C2) / ((mx^2 + my^2 + C1)(sx^2 + sy^2 + C2)),
//       C1 = (0.01 L)^2, C2 = (0.03 L)^2, L = peak (above);
//       (a 0/0 window, possible only when L^2 underflows, counts as 1: both images are 0 there);
//     * SSIM of a channel = mean of SSIM_w over the used windows; of a group = mean over channels;
//     * NaN when no window is used (e.g. a sparse mask), with `ssimWindows` = 0.
//   Identical images give exactly 1.
// - With several channels, MSE, MAE and relMSE average over all samples (pixels x channels), which
//   equals the mean of the per-channel values since every channel has the same counted pixels;
//   peak and max error are over all samples; SSIM is the mean of the per-channel SSIMs.
// - When no pixel is counted (every selected pixel is non-finite), every statistic is NaN,
//   maxErrorX/Y/channel are -1 and `pixels` is 0. This is not an error: the caller sees nonFinite.
//
// Determinism: scalar code; sums are double, accumulated per row and the row partials summed in
// row order (SSIM: per window, windows summed row by row), so results do not depend on the machine
// or the thread count. Only sqrt (IEEE-exact) and log10 (for PSNR alone) come from the library.
//
// Errors (InputError): planes of different sizes, a mask of another size, a mask selecting no
// pixels, test and reference with different channel counts or no channels. Messages use the
// `where` names "test", "reference" and "mask"; gloam compare checks first and names its files.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/plane.h"

namespace gloam {

struct ImageMetrics {
  double rmse = 0, mae = 0, relMse = 0, psnr = 0, ssim = 0, maxError = 0;
  int maxErrorX = -1, maxErrorY = -1, maxErrorChannel = -1;
  double mse = 0;
  double fractionOverHalf = 0;  // counted pixels with |d| > 0.5 in some channel, / pixels
  double peak = 1;              // L of PSNR and SSIM
  int channels = 0;
  int width = 0, height = 0;
  uint64_t pixels = 0;          // counted pixels
  uint64_t nonFinite = 0;       // selected by the mask but not counted (NaN or inf in some channel)
  uint64_t maskedOut = 0;       // not selected by the mask; pixels + nonFinite + maskedOut = w * h
  uint64_t ssimWindows = 0;     // windows used for SSIM (the same for every channel)
};

// One channel. mask: nullptr = every pixel; else pixels where mask->at(x, y) != 0.
ImageMetrics ComputeMetrics(const Plane<float>& test, const Plane<float>& reference,
                            const Plane<uint8_t>* mask = nullptr);
// A group of channels (test[i] is compared with reference[i]); all planes of one size.
ImageMetrics ComputeMetrics(const std::vector<const Plane<float>*>& test,
                            const std::vector<const Plane<float>*>& reference,
                            const Plane<uint8_t>* mask = nullptr);

// A mask from a float plane (e.g. the "coverage" layer of an EXR): 1 where value > 0.5, 0
// elsewhere (NaN gives 0).
Plane<uint8_t> MaskFromPlane(const Plane<float>& plane);
uint64_t CountSelected(const Plane<uint8_t>& mask);

// Per-pixel error for heat maps: max over channels of |test - reference|, NaN where some channel
// of either image is not finite. Its largest finite value equals ImageMetrics::maxError (with no
// mask). Same size checks and errors as ComputeMetrics.
Plane<float> AbsErrorPlane(const std::vector<const Plane<float>*>& test,
                           const std::vector<const Plane<float>*>& reference);

// "inf", "nan" or printf("%.*g") of v; for tables and JSON-free text.
std::string FormatMetric(double v, int precision = 6);

}  // namespace gloam
