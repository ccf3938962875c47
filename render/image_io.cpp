#include "render/image_io.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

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

}  // namespace

Status WriteExr(const std::string& path, const Image& image, ExrPixelType type,
                const ImageMetadata& metadata) {
  const Loaded& l = Module();
  if (!l.module) return Status::Error(path + ": " + l.error);
  return l.module->write_exr(path, image, type, metadata);
}

Status WritePng(const std::string& path, const Image& image) {
  const Loaded& l = Module();
  if (!l.module) return Status::Error(path + ": " + l.error);
  return l.module->write_png(path, image);
}

Result<ImageFile> ReadImage(const std::string& path) {
  const Loaded& l = Module();
  if (!l.module) return Status::Error(path + ": " + l.error);
  return l.module->read_image(path);
}

}  // namespace xmpvo
