// Counts heap allocations made by the current thread inside a scope:
//
//   fmpc::testing::AllocationCounter counter;   // starts counting
//   controller.Step(...);
//   EXPECT_EQ(counter.count(), 0);
//
// Counts global operator new (all forms) and malloc/calloc/realloc calls made
// from code linked into the test executable (our libraries and the Eigen code
// inlined into them; the link uses --wrap).
#pragma once

#include <cstddef>

namespace fmpc::testing {

class AllocationCounter {
 public:
  AllocationCounter() noexcept;
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  /// Allocations made by this thread since construction.
  [[nodiscard]] std::size_t count() const noexcept;

 private:
  std::size_t start_;
  bool was_active_;
};

}  // namespace fmpc::testing
