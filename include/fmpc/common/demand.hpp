// Broken-invariant checks: the first of the three error tiers.
//
//   FMPC_DEMAND(cond)  aborts with file, line and the condition text when cond
//                      is false. For programming errors only (a caller broke a
//                      documented precondition); never for bad user input,
//                      which throws fmpc::InputError at load or construction,
//                      and never for numerical trouble in the control loop,
//                      which is a status value.
#pragma once

namespace fmpc::internal {
[[noreturn]] void DemandFailed(const char* condition, const char* file, int line) noexcept;
}  // namespace fmpc::internal

#define FMPC_DEMAND(condition)                                        \
  do {                                                                \
    if (!(condition)) [[unlikely]] {                                  \
      ::fmpc::internal::DemandFailed(#condition, __FILE__, __LINE__); \
    }                                                                 \
  } while (false)
