// SPDX-License-Identifier: Apache-2.0
// Exit statuses of the xmpvo executable, of each subcommand and of a flythrough job: one list,
// so that the pipeline (jobs/) need not include the command line's header to return them.
#pragma once

namespace xmpvo {

inline constexpr int kExitOk = 0;
inline constexpr int kExitInternal = 1;  // an internal failure, or a frame that failed (I/O)
inline constexpr int kExitBadInput = 2;  // bad arguments or bad input: nothing was done
// An order is wrong for some ray (audit, sort --audit, render --audit, a job's audit with
// fail_on_violation) or an exact method failed silently on a stability case.
inline constexpr int kExitViolations = 3;
inline constexpr int kExitInterrupted = 130;  // 128 + SIGINT, the shell convention

}  // namespace xmpvo
