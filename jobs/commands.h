// The xmpvo subcommands. Each runs with parsed arguments and returns the exit status:
// 0 success, 2 bad arguments or bad input, 1 internal failure (engine/util/exit_status.h).
#pragma once

#include <vector>

#include "engine/util/exit_status.h"
#include "jobs/cli_args.h"

namespace xmpvo {

struct Command {
  CommandSpec spec;
  int (*run)(const Args& args);
};

const Command& InfoCommand();
const Command& ConvertCommand();
const Command& AuditCommand();
const Command& SortCommand();
const Command& BenchCommand();
const Command& RenderCommand();
const Command& DiffCommand();
const Command& RunCommand();
const Command& MergeManifestsCommand();

// All subcommands, in the order `xmpvo --help` lists them.
std::vector<const Command*> AllCommands();

// Prints "xmpvo: error: MESSAGE" on stderr and returns kExitBadInput.
int BadInput(const std::string& message);

}  // namespace xmpvo
