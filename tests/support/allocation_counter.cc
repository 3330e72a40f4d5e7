#include "tests/support/allocation_counter.h"

#include <atomic>

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

#if !defined(__SANITIZE_ADDRESS__) && defined(__GLIBC__)
// glibc's own entry points: an executable's malloc interposes the C library's
// for the whole process, operator new and Eigen included.
extern "C" void* __libc_malloc(size_t size);
extern "C" void* __libc_realloc(void* pointer, size_t size);
extern "C" void* malloc(size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  return __libc_malloc(size);
}
extern "C" void* realloc(void* pointer, size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  return __libc_realloc(pointer, size);
}
#endif

namespace mc::test {

AllocationCounter::AllocationCounter() {
  g_allocations = 0;
  g_counting = true;
}

long AllocationCounter::Stop() {
  g_counting = false;
  return g_allocations;
}

long CountAllocations(const std::function<void()>& body) {
  AllocationCounter counter;
  body();
  return counter.Stop();
}

}  // namespace mc::test
