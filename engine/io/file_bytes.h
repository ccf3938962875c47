// SPDX-License-Identifier: Apache-2.0
// Whole-file reading and durable, atomic whole-file writing: the one place xmpvo reads
// input files whole and writes output files (meshes, orders, manifests, images, charts).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/util/status.h"

namespace xmpvo {

// Checks the first bytes of a file (up to kHeadBytes, fewer when the file is shorter)
// before the rest is read; a failed Status refuses the file.
using HeadCheck = std::function<Status(std::string_view head)>;
inline constexpr size_t kHeadBytes = 4096;

// The file's bytes, or an error naming the file and the reason (missing, a folder, a
// device or FIFO rather than a regular file, unreadable). With `check`, the first bytes
// are read and checked before anything else, so a file of the wrong kind is refused
// without reading it whole (a huge file of zeros is refused at once).
Result<std::string> ReadFileBytes(const std::string& path, const HeadCheck& check = nullptr);

// Up to `max_bytes` from the start of a regular file (same refusals as ReadFileBytes).
Result<std::string> ReadFileHead(const std::string& path, size_t max_bytes);

// Writes `bytes` to `path` durably and atomically: into a temporary file in the same
// folder (every write and the close checked, then fsync), renamed into place, then the
// folder fsynced. On any failure (a full disk, a missing folder, a folder under the final
// name) the temporary file is removed, the final name keeps what it held, and the error
// names `path` and the system's reason. Safe to call concurrently (unique temporaries).
Status WriteFileAtomic(const std::string& path, std::string_view bytes);

// WriteFileAtomic for files that belong together (a TetGen .node/.ele pair): every
// temporary is complete before the first rename, so a failure while writing (a full disk)
// leaves every final name as it was.
Status WriteFilesAtomic(const std::vector<std::pair<std::string, std::string_view>>& files);

}  // namespace xmpvo
