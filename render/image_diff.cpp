// SPDX-License-Identifier: Apache-2.0
#include "render/image_diff.h"

#include <cmath>
#include <limits>
#include <string>

namespace xmpvo {

Result<ImageDiff> CompareImages(const Image& a, const Image& b, double threshold,
                                Image* diff_image) {
  if (a.width != b.width || a.height != b.height)
    return Status::Error("the images differ in size: " + std::to_string(a.width) + "x" +
                         std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                         std::to_string(b.height));
  XMPVO_CHECK_EQ(a.rgba.size(), a.num_pixels() * 4);
  XMPVO_CHECK_EQ(b.rgba.size(), b.num_pixels() * 4);
  ImageDiff d;
  d.pixels = a.num_pixels();
  d.threshold = threshold;
  if (diff_image) *diff_image = Image(a.width, a.height);
  // Sequential on purpose: the sums come out the same on every run, and a frame-sized
  // image compares in milliseconds.
  double sum_sq = 0;
  for (uint64_t p = 0; p < d.pixels; ++p) {
    bool above = false;
    for (int c = 0; c < 4; ++c) {
      double e = std::fabs(double(a.rgba[4 * p + c]) - double(b.rgba[4 * p + c]));
      // A NaN on either side is as wrong as can be: it counts as infinitely far.
      if (std::isnan(e)) e = std::numeric_limits<double>::infinity();
      sum_sq += e * e;
      if (e > threshold) above = true;
      if (e > d.max_abs_error) {
        d.max_abs_error = e;
        d.max_x = uint32_t(p % a.width);
        d.max_y = uint32_t(p / a.width);
      }
      if (diff_image && c < 3) diff_image->rgba[4 * p + c] = float(e);
    }
    if (diff_image) diff_image->rgba[4 * p + 3] = 1.0f;
    if (above) ++d.pixels_above;
  }
  d.rmse = d.pixels ? std::sqrt(sum_sq / double(4 * d.pixels)) : 0.0;
  return d;
}

}  // namespace xmpvo
