#include "interrupt.hpp"

#include <csignal>

namespace fmpc::cli {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "a signal handler may only touch lock-free atomics");

extern "C" void RecordSignal(int signal) {
  int none = 0;
  g_signal.compare_exchange_strong(none, signal);  // keep the first one
  g_stop.store(true);
}

}  // namespace

void CatchInterrupts() noexcept {
  struct sigaction action {};
  action.sa_handler = RecordSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: waitpid returns EINTR
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

const std::atomic<bool>& StopRequested() noexcept { return g_stop; }

int InterruptExitCode() noexcept {
  const int signal = g_signal.load();
  return signal == 0 ? 0 : 128 + signal;
}

}  // namespace fmpc::cli
