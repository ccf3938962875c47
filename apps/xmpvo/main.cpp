// SPDX-License-Identifier: Apache-2.0
// xmpvo: exact visibility ordering and volume rendering of tetrahedral meshes.
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include <tbb/global_control.h>
#include <tbb/info.h>

#include "engine/scene/scene.h"
#include "engine/util/memory.h"
#include "engine/util/worker_threads.h"
#include "jobs/cli/commands.h"
#include "xmpvo/version.h"

namespace {

void PrintTopHelp() {
  std::printf(
      "usage: xmpvo COMMAND [options]\n\n"
      "Exact visibility ordering (MPVO/XMPVO) and volume rendering of unstructured tetrahedral "
      "meshes.\n\n"
      "commands:\n");
  for (const xmpvo::Command* c : xmpvo::AllCommands())
    std::printf("  %-16s %s\n", c->spec.name.c_str(), c->spec.summary.c_str());
  std::printf(
      "\nEvery command accepts --threads N (0 = all cores) and --help.\n"
      "Exit status: 0 success, 2 bad arguments or bad input, 1 internal failure.\n"
      "Run 'xmpvo COMMAND --help' for the options of one command.\n");
}

// Runs one command line; main() wraps it so that oneTBB's worker threads are joined before
// the process exits.
int RunCommandLine(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    PrintTopHelp();
    return args.empty() ? xmpvo::kExitBadInput : xmpvo::kExitOk;
  }
  if (args[0] == "--version") {
    std::printf("xmpvo %s\n", XMPVO_VERSION_STRING);
    return xmpvo::kExitOk;
  }
  const xmpvo::Command* command = nullptr;
  for (const xmpvo::Command* c : xmpvo::AllCommands())
    if (c->spec.name == args[0]) command = c;
  if (!command)
    return xmpvo::BadInput("unknown command '" + args[0] + "'; run 'xmpvo --help' for the list");

  // Exceptions stop here, once: anything that escapes a command is an internal failure.
  try {
    xmpvo::Result<xmpvo::Args> parsed =
        xmpvo::Args::Parse(command->spec, std::vector<std::string>(args.begin() + 1, args.end()));
    if (!parsed.ok()) return xmpvo::BadInput(parsed.message());
    if (parsed->Has("help")) {
      std::fputs(xmpvo::CommandHelp(command->spec).c_str(), stdout);
      return xmpvo::kExitOk;
    }
    const int64_t threads = parsed->GetInt("threads", 0, 0, 4096).value();
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<size_t>(threads));
    return command->run(parsed.value());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "xmpvo: error: out of memory\n");
    return xmpvo::kExitInternal;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xmpvo: internal error: %s\n", e.what());
    return xmpvo::kExitInternal;
  }
}

}  // namespace

int main(int argc, char** argv) {
  xmpvo::KeepFreedMemory();
  xmpvo::WorkerThreads workers;  // joined before static destructors and leak checks run
  return RunCommandLine(argc, argv);
}
