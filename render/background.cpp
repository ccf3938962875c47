// SPDX-License-Identifier: Apache-2.0
#include "render/background.h"

namespace xmpvo {

Result<std::array<float, 4>> MakeBackground(const std::vector<double>& values) {
  if (values.size() != 3 && values.size() != 4)
    return Status::Error(
        "expected R,G,B,A (or R,G,B, opaque): premultiplied, each from 0 to 1, "
        "e.g. 0,0,0,1; got " +
        std::to_string(values.size()) + " numbers");
  std::array<float, 4> rgba{0, 0, 0, 1};
  for (size_t c = 0; c < values.size(); ++c) {
    if (!(values[c] >= 0 && values[c] <= 1))
      return Status::Error("value " + std::to_string(c) + " (" + std::to_string(values[c]) +
                           ") is outside [0, 1]");
    rgba[c] = float(values[c]);
  }
  if (rgba[0] > rgba[3] || rgba[1] > rgba[3] || rgba[2] > rgba[3])
    return Status::Error(
        "premultiplied alpha: r, g and b must not exceed a (half-transparent red is "
        "0.5,0,0,0.5: the colour times its alpha)");
  return rgba;
}

}  // namespace xmpvo
