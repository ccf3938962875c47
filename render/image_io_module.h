// SPDX-License-Identifier: Apache-2.0
// The table of functions the image IO module (image_io_module.cpp, linked with OpenImageIO)
// exports to image_io.cpp. Both sides are built together, so C++ types cross freely; the
// version guards against a stale module beside a newer binary.
#pragma once

#include "render/image_io.h"

namespace xmpvo {

inline constexpr int kImageIoModuleVersion = 2;

// The encoders return the file's bytes; image_io.cpp writes them (WriteFileAtomic), so
// every output of xmpvo goes through one durable writer.
struct ImageIoModule {
  int version;
  Result<std::string> (*encode_exr)(const std::string& path, const Image& image,
                                    ExrPixelType type, const ImageMetadata& metadata);
  Result<std::string> (*encode_png)(const std::string& path, const Image& image);
  Result<ImageFile> (*read_image)(const std::string& path);
};

}  // namespace xmpvo

// The module's one exported symbol.
extern "C" const xmpvo::ImageIoModule* xmpvo_image_io_module();
