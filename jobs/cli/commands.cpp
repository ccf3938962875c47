// SPDX-License-Identifier: Apache-2.0
#include "jobs/cli/commands.h"

#include <cctype>
#include <cstdio>
#include <filesystem>

namespace xmpvo {

std::vector<const Command*> AllCommands() {
  return {&InfoCommand(),    &SortCommand(), &AuditCommand(),
          &RenderCommand(),  &DiffCommand(), &BenchCommand(),
          &ConvertCommand(), &RunCommand(),  &MergeManifestsCommand()};
}

int BadInput(const std::string& message) {
  // Every line carries the prefix: a job with several mistakes lists them one per line.
  size_t start = 0;
  do {
    const size_t end = message.find('\n', start);
    const std::string line = message.substr(start, end == std::string::npos ? end : end - start);
    std::fprintf(stderr, "xmpvo: error: %s\n", line.c_str());
    start = end == std::string::npos ? end : end + 1;
  } while (start != std::string::npos && start < message.size());
  return kExitBadInput;
}

Status CheckOutputFile(const std::string& option, const std::string& path,
                       const std::string& extension) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  const fs::path folder = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::error_code ec;
  if (path.empty()) return Status::Error(option + ": empty file name");
  std::string ext = p.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext != extension)
    return Status::Error(option + " " + path + ": the file must end in " + extension + " (" +
                         (extension == ".exr"
                              ? std::string("an OpenEXR image; use --png FILE.png for a preview")
                              : std::string("an 8-bit preview")) +
                         ")");
  if (!fs::is_directory(folder, ec))
    return Status::Error(option + " " + path + ": the folder " + folder.string() +
                         " does not exist (create it first)");
  if (fs::is_directory(p, ec))
    return Status::Error(option + " " + path + ": is a folder; give a file name");
  return Status::Ok();
}

}  // namespace xmpvo
