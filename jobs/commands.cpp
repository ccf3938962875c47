#include "jobs/commands.h"

#include <cstdio>

namespace xmpvo {

std::vector<const Command*> AllCommands() {
  return {&InfoCommand(), &SortCommand(), &AuditCommand(), &BenchCommand(), &ConvertCommand()};
}

int BadInput(const std::string& message) {
  std::fprintf(stderr, "xmpvo: error: %s\n", message.c_str());
  return kExitBadInput;
}

}  // namespace xmpvo
