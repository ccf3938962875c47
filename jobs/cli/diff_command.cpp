// SPDX-License-Identifier: Apache-2.0
// `xmpvo diff`: the image-difference report between two images of the same size.
#include <charconv>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "jobs/cli/commands.h"
#include "jobs/cli/image_diff_json.h"
#include "render/image_diff.h"
#include "render/image_io.h"

namespace xmpvo {

namespace {

constexpr double kDefaultThreshold = 1.0 / 255;  // about one 8-bit display step

int RunDiff(const Args& args) {
  const std::string a_path = args.positional()[0], b_path = args.positional()[1];
  double threshold = kDefaultThreshold;
  if (args.Has("threshold")) {
    const std::string t = args.Get("threshold");
    auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), threshold);
    if (ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(threshold) ||
        threshold < 0)
      return BadInput("--threshold " + t +
                      ": expected a number >= 0 (an absolute difference per channel, e.g. 0.004)");
  }
  if (args.Has("out"))
    if (Status s = CheckOutputFile("--out", args.Get("out"), ".exr"); !s.ok())
      return BadInput(s.message());
  Result<ImageFile> a = ReadImage(a_path);
  if (!a.ok()) return BadInput(a.message());
  Result<ImageFile> b = ReadImage(b_path);
  if (!b.ok()) return BadInput(b.message());
  const bool want_diff = args.Has("out");
  Image diff_image;
  Result<ImageDiff> d =
      CompareImages(a->image, b->image, threshold, want_diff ? &diff_image : nullptr);
  if (!d.ok()) return BadInput(a_path + " and " + b_path + ": " + d.message());
  if (want_diff) {
    const ImageMetadata meta = {{"xmpvo:diff", "|a - b| per colour channel, alpha 1"},
                                {"xmpvo:a", a_path},
                                {"xmpvo:b", b_path}};
    if (Status w = WriteExr(args.Get("out"), diff_image, ExrPixelType::kFloat, meta); !w.ok())
      return BadInput("--out: " + w.message());
  }
  if (args.Has("json")) {
    nlohmann::ordered_json j;
    j["a"] = a_path;
    j["b"] = b_path;
    j["width"] = a->image.width;
    j["height"] = a->image.height;
    j["pixels"] = d->pixels;
    AddImageDiffJson(d.value(), threshold, j);
    if (want_diff) j["out"] = args.Get("out");
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }
  std::printf(
      "%s vs %s (%ux%u): rmse %.4g, max abs error %.4g at pixel %u,%u; %llu of %llu pixels "
      "(%.3g%%) differ by more than %.4g in some channel\n",
      a_path.c_str(), b_path.c_str(), a->image.width, a->image.height, d->rmse, d->max_abs_error,
      d->max_x, d->max_y, static_cast<unsigned long long>(d->pixels_above),
      static_cast<unsigned long long>(d->pixels), 100.0 * d->share_above(), threshold);
  return kExitOk;
}

}  // namespace

const Command& DiffCommand() {
  static const Command command{
      {"diff",
       "Compare two images of the same size: RMSE, max abs error, pixels above a threshold.",
       "A.exr B.exr [--threshold X] [--out DIFF.exr] [--json]",
       "Images are read through OpenImageIO (EXR, PNG, TIFF, ...) as RGBA, premultiplied.\n"
       "rmse runs over all channels of all pixels; max_abs_error is the largest channel\n"
       "difference and max_error_pixel where it is (x right, y down from the top left);\n"
       "pixels_above counts pixels with some channel differing by more than --threshold\n"
       "(default 1/255). --out writes |A - B| per colour channel as a float EXR.\n"
       "Exit status 0 whatever the difference; 2 on an unreadable file or a size mismatch.",
       {{"threshold", "X", "per-channel difference counted as wrong (default 1/255)"},
        {"out", "DIFF.exr", "write the difference image"},
        {"json", "", "print one JSON object"}},
       2,
       2},
      RunDiff};
  return command;
}

}  // namespace xmpvo
