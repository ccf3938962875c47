// SPDX-License-Identifier: Apache-2.0
// The OpenImageIO half of render/image_io.h, built as a loadable module (libxmpvo_image_io.so)
// that image_io.cpp opens on the first image read or write: Debian's OpenImageIO pulls in
// hundreds of shared libraries that cost every process CPU time and memory at start-up
// (docs/design-notes.md), which `xmpvo info`, `xmpvo sort` and most tests never need.
#include "render/image_io_module.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <system_error>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

namespace xmpvo {

namespace {

namespace fs = std::filesystem;

// OpenImageIO's messages can span lines; one line reads better after "path: ".
std::string OneLine(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s.empty() ? "unknown OpenImageIO error" : s;
}

Status CheckImage(const std::string& path, const Image& image) {
  if (image.width == 0 || image.height == 0)
    return Status::Error(path + ": cannot write an empty image (" + std::to_string(image.width) +
                         " x " + std::to_string(image.height) + " pixels)");
  if (image.rgba.size() != image.num_pixels() * 4)
    return Status::Error(path + ": the image holds " + std::to_string(image.rgba.size()) +
                         " floats, expected 4 per pixel of " + std::to_string(image.width) + " x " +
                         std::to_string(image.height));
  if (image.width > uint32_t(INT32_MAX) || image.height > uint32_t(INT32_MAX))
    return Status::Error(path + ": image too large for OpenImageIO");
  return Status::Ok();
}

// Encodes `data` (described by `data_type`, 4 channels) with the `format` plugin into
// memory; image_io.cpp writes the bytes with WriteFileAtomic. Encoding to memory is what
// makes a full disk visible: OpenEXR writes through a std::ofstream whose final flush,
// at close, fails silently, so ImageOutput::close() returned true for a truncated file.
Result<std::string> Encode(const std::string& path, const char* format,
                           const OIIO::ImageSpec& spec, OIIO::TypeDesc data_type,
                           const void* data) {
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(format);
  if (!out)
    return Status::Error(path + ": OpenImageIO cannot write " + format + ": " +
                         OneLine(OIIO::geterror()));
  if (!out->supports("ioproxy"))
    return Status::Error(path + ": this OpenImageIO cannot encode " + format + " into memory");
  std::vector<unsigned char> buffer;
  OIIO::Filesystem::IOVecOutput proxy(buffer);
  OIIO::ImageSpec config = spec;
  void* proxy_ptr = &proxy;
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
  auto fail = [&](const std::string& what) {
    const std::string message = OneLine(out->geterror());
    out.reset();
    return Status::Error(path + ": " + what + ": " + message);
  };
  if (!out->open(path, config)) return fail("cannot encode the image");
  if (!out->write_image(data_type, data)) return fail("cannot encode the image");
  if (!out->close()) return fail("cannot encode the image");
  out.reset();
  return std::string(reinterpret_cast<const char*>(buffer.data()), buffer.size());
}

float ToSrgb(float x) {
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

uint8_t ToByte(float x) {
  if (!(x > 0)) return 0;  // also NaN
  if (x >= 1) return 255;
  return static_cast<uint8_t>(std::lround(x * 255.0f));
}

std::string FormatName(OIIO::TypeDesc t) {
  if (t == OIIO::TypeDesc::HALF) return "half";
  if (t == OIIO::TypeDesc::FLOAT) return "float";
  if (t == OIIO::TypeDesc::UINT8) return "uint8";
  if (t == OIIO::TypeDesc::UINT16) return "uint16";
  return t.c_str();
}

// "R", "layer.R", "r" all name the red channel.
std::string BaseChannelName(const std::string& name) {
  const size_t dot = name.rfind('.');
  std::string base = dot == std::string::npos ? name : name.substr(dot + 1);
  for (char& c : base) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return base;
}

Result<std::string> ModuleEncodeExr(const std::string& path, const Image& image,
                                    ExrPixelType type, const ImageMetadata& metadata) {
  if (Status s = CheckImage(path, image); !s.ok()) return s;
  OIIO::ImageSpec spec(int(image.width), int(image.height), 4,
                       type == ExrPixelType::kHalf ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
  spec.channelnames = {"R", "G", "B", "A"};
  spec.alpha_channel = 3;
  spec.attribute("compression", "zip");
  for (const auto& [key, value] : metadata) {
    if (key.empty()) return Status::Error(path + ": a metadata attribute has an empty name");
    spec.attribute(key, value);
  }
  return Encode(path, "exr", spec, OIIO::TypeDesc::FLOAT, image.rgba.data());
}

Result<std::string> ModuleEncodePng(const std::string& path, const Image& image) {
  if (Status s = CheckImage(path, image); !s.ok()) return s;
  std::vector<uint8_t> bytes(image.rgba.size());
  for (size_t p = 0; p < image.num_pixels(); ++p) {
    const float* in = &image.rgba[4 * p];
    const float a = in[3];
    for (int c = 0; c < 3; ++c) {
      // Un-premultiply (a PNG stores straight alpha), clamp and encode. The straight
      // colour of an emission-absorption pixel is a weighted mean of the transfer
      // function's colours, so it lies in [0, 1] whenever they do (every colour map does);
      // a tone curve such as x / (1 + x) would only halve the brightness.
      const float x = a > 0 ? std::max(in[c], 0.0f) / a : 0.0f;
      bytes[4 * p + c] = ToByte(ToSrgb(std::min(x, 1.0f)));
    }
    bytes[4 * p + 3] = ToByte(a);
  }
  OIIO::ImageSpec spec(int(image.width), int(image.height), 4, OIIO::TypeDesc::UINT8);
  spec.channelnames = {"R", "G", "B", "A"};
  spec.alpha_channel = 3;
  // The bytes are already straight alpha and sRGB: OpenImageIO must not divide by alpha.
  spec.attribute("oiio:UnassociatedAlpha", 1);
  spec.attribute("oiio:ColorSpace", "sRGB");
  return Encode(path, "png", spec, OIIO::TypeDesc::UINT8, bytes.data());
}

Result<ImageFile> ModuleReadImage(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec))
    return Status::Error(path +
                         ": no such file (check the path; relative paths are taken from the "
                         "current folder)");
  if (fs::is_directory(path, ec)) return Status::Error(path + ": is a folder, not an image");
  // Read the stored values as they are; straight alpha is premultiplied below, by a plain
  // product (OpenImageIO's own conversion would linearize 8-bit colour first).
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path, &config);
  if (!in) return Status::Error(path + ": cannot read as an image: " + OneLine(OIIO::geterror()));
  const OIIO::ImageSpec& spec = in->spec();
  const int nch = spec.nchannels;
  if (spec.width <= 0 || spec.height <= 0 || spec.depth > 1 || nch <= 0 || spec.deep)
    return Status::Error(path + ": not a flat 2D image (" + std::to_string(spec.width) + " x " +
                         std::to_string(spec.height) + " x " + std::to_string(spec.depth) + ", " +
                         std::to_string(nch) + " channels)");
  ImageFile file;
  file.pixel_format = FormatName(spec.format);
  const uint32_t w = uint32_t(spec.width), h = uint32_t(spec.height);
  std::vector<float> data(size_t(w) * h * size_t(nch));
  if (!in->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, data.data()))
    return Status::Error(path + ": cannot read the pixels: " + OneLine(in->geterror()));
  const bool straight_alpha = spec.get_int_attribute("oiio:UnassociatedAlpha", 0) != 0;
  for (const OIIO::ParamValue& p : spec.extra_attribs)
    if (p.type() == OIIO::TypeDesc::STRING)
      file.metadata.emplace_back(p.name().string(), p.get_ustring().string());
  in->close();

  // Which source channel feeds R, G, B, A (-1: none).
  int src[4] = {-1, -1, -1, -1};
  int grey = -1;
  for (int c = 0; c < nch; ++c) {
    const std::string base =
        BaseChannelName(c < int(spec.channelnames.size()) ? spec.channelnames[c] : "");
    const char* names[4] = {"R", "G", "B", "A"};
    for (int k = 0; k < 4; ++k)
      if (base == names[k] && src[k] < 0) src[k] = c;
    if (base == "Y" && grey < 0) grey = c;
  }
  if (src[3] < 0 && spec.alpha_channel >= 0 && spec.alpha_channel < nch)
    src[3] = spec.alpha_channel;
  if (src[0] < 0 && src[1] < 0 && src[2] < 0) {
    if (grey < 0 && nch <= 2) grey = 0;
    if (grey >= 0) {
      src[0] = src[1] = src[2] = grey;
      if (src[3] < 0 && nch == 2) src[3] = 1 - grey;
    } else {
      for (int k = 0; k < 3; ++k) src[k] = k;
    }
  }
  file.image = Image(w, h);
  const size_t n = file.image.num_pixels();
  for (size_t p = 0; p < n; ++p)
    for (int k = 0; k < 4; ++k)
      file.image.rgba[4 * p + k] = src[k] >= 0 ? data[p * size_t(nch) + size_t(src[k])]
                                   : k == 3    ? 1.0f
                                               : 0.0f;
  if (straight_alpha && src[3] >= 0)
    for (size_t p = 0; p < n; ++p)
      for (int k = 0; k < 3; ++k) file.image.rgba[4 * p + k] *= file.image.rgba[4 * p + 3];
  return file;
}

constexpr ImageIoModule kModule = {kImageIoModuleVersion, ModuleEncodeExr, ModuleEncodePng,
                                   ModuleReadImage};

}  // namespace

}  // namespace xmpvo

extern "C" __attribute__((visibility("default"))) const xmpvo::ImageIoModule*
xmpvo_image_io_module() {
  return &xmpvo::kModule;
}
