// SPDX-License-Identifier: Apache-2.0
#include "render/image_io.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string_view>

#include "engine/io/file_bytes.h"
#include "render/image_io_module.h"

namespace xmpvo {

namespace {

constexpr const char* kModuleName = "libxmpvo_image_io.so";

struct Loaded {
  const ImageIoModule* module = nullptr;
  std::string error;
};

// Where the module may be: $XMPVO_IMAGE_IO_MODULE, beside the running executable or in
// <exe>/../<libdir>/xmpvo (an installed, possibly moved, prefix), beside the shared object
// holding this code (the installed libxmpvo, the Python extension) or in its xmpvo/
// folder, the installed <libdir>/xmpvo, then the build folder it was built in.
std::vector<std::string> Candidates() {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  if (const char* env = std::getenv("XMPVO_IMAGE_IO_MODULE"); env && *env) out.push_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back((exe.parent_path() / kModuleName).string());
#ifdef XMPVO_INSTALL_LIBDIR
  if (!ec)
    out.push_back(
        (exe.parent_path().parent_path() / XMPVO_INSTALL_LIBDIR / "xmpvo" / kModuleName).string());
#endif
  Dl_info info{};
  static const int anchor = 0;  // any object of this shared object: dladdr names its file
  if (dladdr(&anchor, &info) && info.dli_fname) {
    const fs::path here = fs::weakly_canonical(info.dli_fname, ec).parent_path();
    if (!ec && (exe.empty() || here != exe.parent_path())) {
      out.push_back((here / kModuleName).string());
      out.push_back((here / "xmpvo" / kModuleName).string());
    }
  }
#ifdef XMPVO_INSTALL_MODULE_DIR
  out.push_back(std::string(XMPVO_INSTALL_MODULE_DIR) + "/" + kModuleName);
#endif
#ifdef XMPVO_MODULE_DIR
  out.push_back(std::string(XMPVO_MODULE_DIR) + "/" + kModuleName);
#endif
  return out;
}

const Loaded& Module() {
  static Loaded loaded;
  static std::once_flag once;
  std::call_once(once, [] {
    std::string tried;
    for (const std::string& path : Candidates()) {
      std::error_code ec;
      if (!std::filesystem::exists(path, ec)) {
        tried += (tried.empty() ? "" : ", ") + path;
        continue;
      }
      void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        const char* why = dlerror();
        loaded.error = "cannot load the image IO module " + path + ": " + (why ? why : "?");
        return;
      }
      using Entry = const ImageIoModule* (*)();
      auto entry = reinterpret_cast<Entry>(dlsym(handle, "xmpvo_image_io_module"));
      const ImageIoModule* m = entry ? entry() : nullptr;
      if (!m || m->version != kImageIoModuleVersion) {
        loaded.error = path + " is not this build's image IO module (rebuild xmpvo)";
        return;
      }
      loaded.module = m;
      return;
    }
    loaded.error = std::string("image IO module ") + kModuleName + " not found (looked at " +
                   tried + "); build the xmpvo_image_io target or set XMPVO_IMAGE_IO_MODULE";
  });
  return loaded;
}

// The signatures of the formats OpenImageIO reads here; a file matching none is refused
// before OpenImageIO sees it (it would read /dev/zero forever).
bool LooksLikeImage(std::string_view head, const std::string& path) {
  static constexpr std::string_view kMagic[] = {
      std::string_view("\x76\x2f\x31\x01", 4),      // OpenEXR
      "\x89PNG\r\n\x1a\n",                          // PNG
      std::string_view("II*\0", 4), std::string_view("MM\0*", 4),  // TIFF
      "\xff\xd8\xff",                                // JPEG
      "#?",                                           // Radiance HDR
      "BM", "GIF8", "8BPS", "RIFF", "SDPX", "XPDS", "SIMPLE", std::string_view("\0\0\0\x0cjP  ", 8),
      "gimp xcf", "\x01\xda"};                        // BMP .. SGI
  for (std::string_view m : kMagic)
    if (head.substr(0, m.size()) == m) return true;
  if (head.size() >= 2 && head[0] == 'P' && head[1] >= '1' && head[1] <= '7') return true;  // PNM
  if (head.substr(0, 3) == "PF\n" || head.substr(0, 3) == "Pf\n") return true;  // PFM (float)
  // Targa has no signature: its extension decides.
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".tga" || ext == ".tpic";
}

}  // namespace

Status WriteExr(const std::string& path, const Image& image, ExrPixelType type,
                const ImageMetadata& metadata) {
  const Loaded& l = Module();
  if (!l.module) return Status::Error(path + ": " + l.error);
  Result<std::string> bytes = l.module->encode_exr(path, image, type, metadata);
  if (!bytes.ok()) return bytes.status();
  return WriteFileAtomic(path, bytes.value());
}

Status WritePng(const std::string& path, const Image& image) {
  const Loaded& l = Module();
  if (!l.module) return Status::Error(path + ": " + l.error);
  Result<std::string> bytes = l.module->encode_png(path, image);
  if (!bytes.ok()) return bytes.status();
  return WriteFileAtomic(path, bytes.value());
}

Result<ImageFile> ReadImage(const std::string& path) {
  const Loaded& l = Module();
  if (!l.module) return Status::Error(path + ": " + l.error);
  Result<std::string> head = ReadFileHead(path, 16);
  if (!head.ok()) return head.status();
  if (!LooksLikeImage(head.value(), path))
    return Status::Error(path +
                         ": not an image: its first bytes match no image format (EXR, PNG, "
                         "TIFF, JPEG, HDR, PNM, PFM, BMP, GIF, ...)");
  return l.module->read_image(path);
}

}  // namespace xmpvo
