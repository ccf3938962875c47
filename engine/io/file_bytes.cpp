#include "engine/io/file_bytes.h"

#include <unistd.h>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace xmpvo {

Result<std::string> ReadFileBytes(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    return Status::Error(
        path + ": no such file (check the path; relative paths are taken from the current folder)");
  if (std::filesystem::is_directory(path, ec))
    return Status::Error(path + ": is a folder, not a mesh file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(path + ": cannot open: " + std::strerror(errno));
  std::string bytes;
  in.seekg(0, std::ios::end);
  std::streamoff size = in.tellg();
  if (size < 0) return Status::Error(path + ": cannot determine the file size");
  bytes.resize(static_cast<size_t>(size));
  in.seekg(0, std::ios::beg);
  in.read(bytes.data(), size);
  if (!in) return Status::Error(path + ": read error: " + std::strerror(errno));
  return bytes;
}

Status WriteFileAtomic(const std::string& path, const std::string& bytes) {
  std::filesystem::path final_path(path);
  std::filesystem::path tmp = final_path;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return Status::Error(path + ": cannot create: " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      return Status::Error(path + ": write failed (disk full?): " + std::strerror(errno));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, final_path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return Status::Error(path + ": cannot rename the temporary file into place: " + ec.message());
  }
  return Status::Ok();
}

}  // namespace xmpvo
