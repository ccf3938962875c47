// SPDX-License-Identifier: Apache-2.0
// The xmpvo subcommands. Each runs with parsed arguments and returns the exit status:
// 0 success, 2 bad arguments or bad input, 1 internal failure (engine/util/exit_status.h).
#pragma once

#include <vector>

#include "engine/util/exit_status.h"
#include "jobs/cli/cli_args.h"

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

// Prints "xmpvo: error: MESSAGE" on stderr (each line of a multi-line message) and returns
// kExitBadInput.
int BadInput(const std::string& message);

// An output file named by `option`, checked before the work that fills it: not empty, ends
// in `extension` (".exr", ".png"; any case: the writers do not pick a format by name), its
// folder exists, and it is not a folder.
Status CheckOutputFile(const std::string& option, const std::string& path,
                       const std::string& extension);

}  // namespace xmpvo
