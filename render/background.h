// SPDX-License-Identifier: Apache-2.0
// A background as a user writes it (`xmpvo render --background`, a job's render.background),
// checked the same way for both: 3 numbers (opaque: a = 1) or 4, premultiplied RGBA, each in
// [0, 1], with r, g, b <= a (premultiplied colour cannot exceed its alpha: half-transparent
// red is 0.5, 0, 0, 0.5). Goes under the volume as RenderSettings::background.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "engine/util/status.h"

namespace xmpvo {

// The message says what is wrong; the caller names the option or JSON path.
Result<std::array<float, 4>> MakeBackground(const std::vector<double>& values);

}  // namespace xmpvo
