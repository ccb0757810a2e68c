// SIGINT and SIGTERM for `fmpc run` and `fmpc compare` (docs/cli.md, exit
// statuses): the handler only records the signal; the runner's stop flag ends
// the run at the next step, the results folder is written as usual (the
// summary then says "completed": false, "termination": "interrupted"), figures
// are skipped, and the tool exits 128 + signal (130 for SIGINT, 143 for
// SIGTERM). No file is left half-written or under a temporary name.
#pragma once

#include <atomic>

namespace fmpc::cli {

/// Installs the recording handlers for SIGINT and SIGTERM (sigaction without
/// SA_RESTART, so a blocking waitpid returns EINTR). Idempotent.
void CatchInterrupts() noexcept;

/// Set (once, by the handler) when SIGINT or SIGTERM arrived; the flag to
/// pass to sim::ScenarioRunner::Run.
const std::atomic<bool>& StopRequested() noexcept;

/// 128 + the first signal received (130 SIGINT, 143 SIGTERM), or 0 if none.
int InterruptExitCode() noexcept;

}  // namespace fmpc::cli
