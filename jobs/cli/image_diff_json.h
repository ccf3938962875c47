// SPDX-License-Identifier: Apache-2.0
// The JSON keys of an image comparison, shared by `xmpvo diff` and `xmpvo render
// --compare-reference` so both report the same names.
#pragma once

#include <nlohmann/json.hpp>

#include "render/image_diff.h"

namespace xmpvo {

inline void AddImageDiffJson(const ImageDiff& d, double threshold, nlohmann::ordered_json& j) {
  j["rmse"] = d.rmse;
  j["max_abs_error"] = d.max_abs_error;
  j["max_error_pixel"] = {d.max_x, d.max_y};
  j["pixels_above"] = d.pixels_above;
  j["share_above"] = d.share_above();
  j["threshold"] = threshold;
}

}  // namespace xmpvo
