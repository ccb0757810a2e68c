// Counts heap calls made by the current thread inside a scope, for the
// "no heap use in the control loop" contract:
//
//   fmpc::testing::HeapCounter counter;   // starts counting
//   controller.Step(...);
//   EXPECT_EQ(counter.count(), 0);
//
// Counts global operator new (all forms) and malloc/calloc/realloc calls made
// from code linked into the test executable (our libraries and the Eigen code
// inlined into them; the link uses --wrap). ("Heap", not "allocation": the
// control allocator is control::Allocator.)
#pragma once

#include <cstddef>

namespace fmpc::testing {

class HeapCounter {
 public:
  HeapCounter() noexcept;
  ~HeapCounter();
  HeapCounter(const HeapCounter&) = delete;
  HeapCounter& operator=(const HeapCounter&) = delete;

  /// Heap calls (operator new, malloc, calloc, realloc) made by this thread
  /// since construction.
  [[nodiscard]] std::size_t count() const noexcept;

 private:
  std::size_t start_;
  bool was_active_;
};

}  // namespace fmpc::testing
