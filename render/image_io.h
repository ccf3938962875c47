// Writing and reading images through OpenImageIO. Every write goes to a temporary name in
// the destination folder and is renamed into place, so a final name never holds a
// truncated file.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "engine/util/status.h"
#include "render/image.h"

namespace xmpvo {

enum class ExrPixelType { kHalf, kFloat };

// String attributes written into the EXR header, e.g. {"xmpvo:method", "xmpvo"}.
using ImageMetadata = std::vector<std::pair<std::string, std::string>>;

// RGBA EXR (premultiplied, as OpenEXR expects), half or float, zip compression.
Status WriteExr(const std::string& path, const Image& image, ExrPixelType type,
                const ImageMetadata& metadata);
// 8-bit RGBA PNG preview: un-premultiplied, Reinhard tone map x / (1 + x), sRGB encoded.
Status WritePng(const std::string& path, const Image& image);

struct ImageFile {
  Image image;  // RGBA (missing channels: 0, alpha 1)
  ImageMetadata metadata;
};
// Reads any format OpenImageIO knows; the error names the file.
Result<ImageFile> ReadImage(const std::string& path);

}  // namespace xmpvo
