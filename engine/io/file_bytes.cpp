// SPDX-License-Identifier: Apache-2.0
#include "engine/io/file_bytes.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>
#include <vector>

namespace xmpvo {

namespace {

namespace fs = std::filesystem;

std::string ErrnoText(int err) {
  std::string s = std::strerror(err);
  if (err == ENOSPC || err == EDQUOT) s += " (the disk is full; free space and run again)";
  return s;
}

// A descriptor closed on every path.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
  // close() with its error; the descriptor is gone either way.
  int Close() {
    const int r = ::close(fd);
    fd = -1;
    return r == 0 ? 0 : errno;
  }
};

// Opens `path` for reading if it is a regular file (a device such as /dev/zero or a FIFO
// would never end, or block).
Status OpenRegular(const std::string& path, Fd& f) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ENOENT)
      return Status::Error(path +
                           ": no such file (check the path; relative paths are taken from the "
                           "current folder)");
    return Status::Error(path + ": cannot open: " + ErrnoText(err));
  }
  if (S_ISDIR(st.st_mode)) return Status::Error(path + ": is a folder, not a file");
  if (!S_ISREG(st.st_mode))
    return Status::Error(path + ": not a regular file (a device, FIFO or socket); give a file");
  // O_NONBLOCK: a FIFO swapped in after stat() must not block the open.
  f.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (f.fd < 0) return Status::Error(path + ": cannot open: " + ErrnoText(errno));
  if (::fstat(f.fd, &st) != 0 || !S_ISREG(st.st_mode))
    return Status::Error(path + ": not a regular file (a device, FIFO or socket); give a file");
  return Status::Ok();
}

// Appends up to `n` bytes (fewer at the end of the file) to `out`.
Status ReadUpTo(const std::string& path, int fd, size_t n, std::string& out) {
  const size_t start = out.size();
  out.resize(start + n);
  size_t got = 0;
  while (got < n) {
    const ssize_t r = ::read(fd, out.data() + start + got, n - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      const int err = errno;
      out.resize(start + got);
      return Status::Error(path + ": read error: " + ErrnoText(err));
    }
    if (r == 0) break;
    got += size_t(r);
  }
  out.resize(start + got);
  return Status::Ok();
}

Status WriteAll(int fd, std::string_view bytes, int& err) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w < 0) {
      err = errno;
      return Status::Error("");
    }
    done += size_t(w);
  }
  return Status::Ok();
}

// Same folder as the destination (so the rename cannot cross file systems), unique per
// process and call, so concurrent writes never share a temporary file.
std::string TempPath(const std::string& path) {
  static std::atomic<uint64_t> counter{0};
  return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
}

}  // namespace

Result<std::string> ReadFileBytes(const std::string& path, const HeadCheck& check) {
  Fd f;
  if (Status s = OpenRegular(path, f); !s.ok()) return s;
  std::string bytes;
  if (check) {
    if (Status s = ReadUpTo(path, f.fd, kHeadBytes, bytes); !s.ok()) return s;
    if (Status s = check(bytes); !s.ok()) return s;
    if (bytes.size() < kHeadBytes) return bytes;  // the whole file
  }
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) return Status::Error(path + ": cannot stat: " + ErrnoText(errno));
  const size_t size = size_t(st.st_size);
  if (size > bytes.size()) bytes.reserve(size);
  // Read to the end, whatever the size said (a file may grow while read).
  for (;;) {
    const size_t before = bytes.size();
    const size_t want = size > before ? size - before : size_t(1) << 16;
    if (Status s = ReadUpTo(path, f.fd, want, bytes); !s.ok()) return s;
    if (bytes.size() < before + want) break;
  }
  return bytes;
}

Result<std::string> ReadFileHead(const std::string& path, size_t max_bytes) {
  Fd f;
  if (Status s = OpenRegular(path, f); !s.ok()) return s;
  std::string bytes;
  if (Status s = ReadUpTo(path, f.fd, max_bytes, bytes); !s.ok()) return s;
  return bytes;
}

namespace {

// The checks before anything is written, then `bytes` in a complete, durable temporary
// file beside `path` (every write and the close checked, fsync); its name in `*tmp_out`.
// On failure nothing is left behind.
Status WriteTemporary(const std::string& path, std::string_view bytes, std::string* tmp_out) {
  const fs::path final_path(path);
  const fs::path folder = final_path.has_parent_path() ? final_path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    return Status::Error(path + ": cannot write: the folder " + folder.string() +
                         (fs::exists(folder, ec) ? " is not a folder" : " does not exist") +
                         " (create it first)");
  if (fs::is_directory(final_path, ec))
    return Status::Error(path + ": cannot write: a folder has that name (give a file name)");

  const std::string tmp = TempPath(path);
  Fd f;
  f.fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (f.fd < 0) return Status::Error(path + ": cannot create: " + ErrnoText(errno));
  // Any failure from here: the temporary file goes, the final name keeps what it held.
  auto fail = [&](const char* what, int err) {
    if (f.fd >= 0) f.Close();
    ::unlink(tmp.c_str());
    return Status::Error(path + ": " + what + ": " + ErrnoText(err));
  };
  int err = 0;
  if (!WriteAll(f.fd, bytes, err).ok()) return fail("write failed", err);
  // Complete and on disk before it gets the final name (a crash after the rename must not
  // leave a final name on an empty file).
  if (::fsync(f.fd) != 0) return fail("write failed (fsync)", errno);
  if (const int e = f.Close(); e != 0) return fail("write failed (close)", e);
  *tmp_out = tmp;
  return Status::Ok();
}

// Renames the finished temporary into place, then makes the rename durable by syncing
// the folder.
Status RenameIntoPlace(const std::string& tmp, const std::string& path) {
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    return Status::Error(path + ": cannot rename the temporary file into place: " + ErrnoText(e));
  }
  const fs::path final_path(path);
  const fs::path folder = final_path.has_parent_path() ? final_path.parent_path() : fs::path(".");
  Fd dir;
  dir.fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir.fd < 0 || ::fsync(dir.fd) != 0) {
    const int e = errno;
    if (e != EINVAL && e != EROFS)  // file systems that cannot sync folders
      return Status::Error(path + ": written, but syncing its folder failed: " + ErrnoText(e));
  }
  return Status::Ok();
}

}  // namespace

Status WriteFileAtomic(const std::string& path, std::string_view bytes) {
  return WriteFilesAtomic({{path, bytes}});
}

Status WriteFilesAtomic(const std::vector<std::pair<std::string, std::string_view>>& files) {
  // Every file complete in its temporary before any final name changes: a full disk while
  // writing the second of a pair leaves both final names as they were.
  std::vector<std::string> tmps;
  for (const auto& [path, bytes] : files) {
    std::string tmp;
    if (Status s = WriteTemporary(path, bytes, &tmp); !s.ok()) {
      for (const std::string& t : tmps) ::unlink(t.c_str());
      return s;
    }
    tmps.push_back(tmp);
  }
  for (size_t i = 0; i < files.size(); ++i)
    if (Status s = RenameIntoPlace(tmps[i], files[i].first); !s.ok()) {
      for (size_t k = i + 1; k < files.size(); ++k) ::unlink(tmps[k].c_str());
      return s;
    }
  return Status::Ok();
}

}  // namespace xmpvo
