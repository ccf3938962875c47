// SPDX-License-Identifier: Apache-2.0
// Frame ranges for `xmpvo run --frames A:B[:S]`: frames A, A+S, ... below B (half-open,
// like Python slices), so `0:24` and `24:48` split a 48-frame job in two. A or B may be
// left out (`:24`, `24:`); a single number is that one frame.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/util/status.h"

namespace xmpvo {

struct FrameRange {
  uint32_t first = 0, end = 0, step = 1;

  std::vector<uint32_t> Indices() const;
  bool Covers(uint32_t num_frames) const { return first == 0 && end >= num_frames && step == 1; }
  std::string Text() const;  // "A:B:S"
};

// The whole job.
inline FrameRange AllFrames(uint32_t num_frames) { return {0, num_frames, 1}; }

// Parses `text` for a job of `num_frames` frames. Refused (the message says the job's
// range): A at or past the end, B past the end, B <= A, S < 1, anything not a number.
Result<FrameRange> ParseFrameRange(const std::string& text, uint32_t num_frames);

}  // namespace xmpvo
