#include "support/heap_counter.hpp"

#include <cstdlib>
#include <new>

namespace {
thread_local std::size_t g_heap_calls = 0;
thread_local bool g_active = false;

void Note() noexcept {
  if (g_active) ++g_heap_calls;
}

void* AlignedHeapBlock(std::size_t size, std::align_val_t align) {
  Note();
  void* p = std::aligned_alloc(
      static_cast<std::size_t>(align),
      (size + static_cast<std::size_t>(align) - 1) & ~(static_cast<std::size_t>(align) - 1));
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

extern "C" {
void* __real_malloc(std::size_t size);
void* __real_calloc(std::size_t n, std::size_t size);
void* __real_realloc(void* p, std::size_t size);
void* __wrap_malloc(std::size_t size) {
  Note();
  return __real_malloc(size);
}
void* __wrap_calloc(std::size_t n, std::size_t size) {
  Note();
  return __real_calloc(n, size);
}
void* __wrap_realloc(void* p, std::size_t size) {
  Note();
  return __real_realloc(p, size);
}
}

// The wrapped std::malloc above already counts, so operator new only counts
// through it; it must not count twice.
void* operator new(std::size_t size) {
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t align) {
  return AlignedHeapBlock(size, align);
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return AlignedHeapBlock(size, align);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace fmpc::testing {

HeapCounter::HeapCounter() noexcept : start_(g_heap_calls), was_active_(g_active) {
  g_active = true;
}

HeapCounter::~HeapCounter() { g_active = was_active_; }

std::size_t HeapCounter::count() const noexcept { return g_heap_calls - start_; }

}  // namespace fmpc::testing
