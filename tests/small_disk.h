// SPDX-License-Identifier: Apache-2.0
// A small, nearly full file system for tests of write failures: a tmpfs of a few hundred
// KiB mounted on a fresh folder (needs root with CAP_SYS_ADMIN; tests skip where it cannot
// be mounted, saying why), unmounted when the object goes.
#pragma once

#include <sys/mount.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

#include "test_folder.h"

namespace xmpvo::test {

class SmallDisk {
 public:
  // `kib` KiB of space at Folder(name).
  SmallDisk(const std::string& name, int kib) : path_(Folder(name)) {
    const std::string options = "size=" + std::to_string(kib) + "k";
    if (::mount("tmpfs", path_.c_str(), "tmpfs", 0, options.c_str()) == 0)
      mounted_ = true;
    else
      why_ = std::string("cannot mount a tmpfs on ") + path_ + " (" + std::strerror(errno) +
             "; needs root with CAP_SYS_ADMIN), so the full-disk case is not run here";
  }
  ~SmallDisk() {
    if (mounted_) ::umount2(path_.c_str(), MNT_DETACH);
  }
  SmallDisk(const SmallDisk&) = delete;
  SmallDisk& operator=(const SmallDisk&) = delete;

  bool mounted() const { return mounted_; }
  const std::string& why_not() const { return why_; }
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }
  // Names in the folder (leftover temporaries show up here).
  std::vector<std::string> Entries() const {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(path_))
      out.push_back(e.path().filename().string());
    return out;
  }

 private:
  std::string path_;
  bool mounted_ = false;
  std::string why_;
};

}  // namespace xmpvo::test
