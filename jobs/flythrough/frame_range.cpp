// SPDX-License-Identifier: Apache-2.0
#include "jobs/flythrough/frame_range.h"

#include <charconv>

namespace xmpvo {

namespace {

bool ParseIndex(const std::string& s, uint32_t* out) {
  if (s.empty()) return false;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && ptr == s.data() + s.size();
}

}  // namespace

std::vector<uint32_t> FrameRange::Indices() const {
  std::vector<uint32_t> out;
  for (uint64_t i = first; i < end; i += step) out.push_back(uint32_t(i));
  return out;
}

std::string FrameRange::Text() const {
  return std::to_string(first) + ":" + std::to_string(end) + ":" + std::to_string(step);
}

Result<FrameRange> ParseFrameRange(const std::string& text, uint32_t num_frames) {
  const std::string job = "the job has " + std::to_string(num_frames) + " frames, 0 to " +
                          std::to_string(num_frames - 1);
  auto bad = [&](const std::string& why) {
    return Status::Error("--frames " + text + ": " + why +
                         " (expected A:B[:S], frames A, A+S, ... below B; " + job + ")");
  };
  std::vector<std::string> parts(1);
  for (char c : text) {
    if (c == ':')
      parts.emplace_back();
    else
      parts.back() += c;
  }
  if (parts.size() > 3) return bad("too many ':'");
  FrameRange r{0, num_frames, 1};
  if (parts.size() == 1) {
    if (!ParseIndex(parts[0], &r.first)) return bad("not a frame number");
    r.end = r.first + 1;
  } else {
    if (!parts[0].empty() && !ParseIndex(parts[0], &r.first)) return bad("A is not a number");
    if (!parts[1].empty() && !ParseIndex(parts[1], &r.end)) return bad("B is not a number");
    if (parts.size() == 3 && (!ParseIndex(parts[2], &r.step) || r.step < 1))
      return bad("S must be a whole number of at least 1");
  }
  if (r.first >= num_frames) return bad("A is past the last frame");
  if (r.end > num_frames) return bad("B is past the end");
  if (r.end <= r.first) return bad("B must be greater than A");
  return r;
}

}  // namespace xmpvo
