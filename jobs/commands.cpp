#include "jobs/commands.h"

#include <cstdio>

namespace xmpvo {

std::vector<const Command*> AllCommands() {
  return {&InfoCommand(),    &SortCommand(), &AuditCommand(),
          &RenderCommand(),  &DiffCommand(), &BenchCommand(),
          &ConvertCommand(), &RunCommand(),  &MergeManifestsCommand()};
}

int BadInput(const std::string& message) {
  std::fprintf(stderr, "xmpvo: error: %s\n", message.c_str());
  return kExitBadInput;
}

}  // namespace xmpvo
