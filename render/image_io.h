// SPDX-License-Identifier: Apache-2.0
// Writing and reading images through OpenImageIO. Every image is encoded in memory and
// written by WriteFileAtomic (engine/io/file_bytes.h): a temporary name in the destination
// folder, every write checked, fsync, rename, so a final name never holds a truncated file
// (not even on a full disk); on any failure the temporary file is removed and the error
// names the destination and the reason (e.g. a missing folder, no space left). An existing
// file under the final name is replaced only by a complete new one. ReadImage refuses
// anything but a regular file that starts like an image (magic bytes), before OpenImageIO
// sees it.
//
// Loading OpenImageIO (Debian's, with its hundreds of shared libraries) costs a process
// CPU time and memory, so it lives in a module (libxmpvo_image_io.so, beside the
// executables) opened on the first call here. Costs: docs/design-notes.md.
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

// RGBA EXR (channels R, G, B, A; premultiplied, as OpenEXR expects), half or float, zip
// compression; each metadata pair becomes a string attribute of the header. Fails on an
// empty image, a pixel buffer of the wrong size or an empty key.
Status WriteExr(const std::string& path, const Image& image, ExrPixelType type,
                const ImageMetadata& metadata);
// 8-bit RGBA PNG preview: un-premultiplied, clamped to [0, 1], sRGB encoded; alpha stored
// linearly (clamped to [0, 1]).
Status WritePng(const std::string& path, const Image& image);

struct ImageFile {
  Image image;               // RGBA (missing channels: 0, alpha 1)
  ImageMetadata metadata;    // the string attributes of the header, as the reader lists them
  std::string pixel_format;  // as stored: "half", "float", "uint8", ...
};
// Reads the first subimage of any format OpenImageIO knows, as float. Channels are taken
// by name (R, G, B, A, or a layer's "*.R" ...; Y for grey), else by position (1 or 2
// channels: grey and alpha; 3 or more: R, G, B and the alpha channel if marked). A file with
// straight alpha (PNG, TIFF) comes back premultiplied like Image: the stored colour times
// alpha. The error names the file.
Result<ImageFile> ReadImage(const std::string& path);

}  // namespace xmpvo
