// Whole-file reading and atomic whole-file writing.
#pragma once

#include <string>

#include "engine/util/status.h"

namespace xmpvo {

// The file's bytes, or an error naming the file and the reason (missing, unreadable).
Result<std::string> ReadFileBytes(const std::string& path);

// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so
// an interrupted write never leaves a truncated file under the final name.
Status WriteFileAtomic(const std::string& path, const std::string& bytes);

}  // namespace xmpvo
