// SPDX-License-Identifier: Apache-2.0
// Comparing two images of the same size, channel by channel (RGBA, premultiplied).
#pragma once

#include <cstdint>
#include <optional>

#include "engine/util/status.h"
#include "render/image.h"

namespace xmpvo {

struct ImageDiff {
  double rmse = 0;           // over all channels of all pixels
  double max_abs_error = 0;  // over all channels
  uint32_t max_x = 0, max_y = 0;
  uint64_t pixels = 0;
  uint64_t pixels_above = 0;  // pixels with some channel differing by more than threshold
  double threshold = 0;
  double share_above() const { return pixels ? double(pixels_above) / double(pixels) : 0; }
};

// Fails when the sizes differ. With `diff_image`, writes |a - b| per colour channel, alpha 1
// (alpha differences count in the numbers but are not drawn). A NaN on either side counts as
// an infinite difference. Sequential, deterministic: cheap next to a render
// (docs/design-notes.md).
Result<ImageDiff> CompareImages(const Image& a, const Image& b, double threshold,
                                Image* diff_image = nullptr);

}  // namespace xmpvo
