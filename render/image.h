// SPDX-License-Identifier: Apache-2.0
// Image: an RGBA float image, premultiplied alpha, row-major with y down (row 0 is the
// top of the picture, as pixel (x, y) of engine/geometry/camera.h).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace xmpvo {

struct Image {
  uint32_t width = 0, height = 0;
  std::vector<float> rgba;  // 4 per pixel

  Image() = default;
  Image(uint32_t w, uint32_t h) : width(w), height(h), rgba(size_t(w) * h * 4, 0.0f) {}
  float* pixel(uint32_t x, uint32_t y) { return &rgba[(size_t(y) * width + x) * 4]; }
  const float* pixel(uint32_t x, uint32_t y) const { return &rgba[(size_t(y) * width + x) * 4]; }
  uint64_t num_pixels() const { return uint64_t(width) * height; }
};

}  // namespace xmpvo
