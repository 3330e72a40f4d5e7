#pragma once

// Counts the process's malloc/realloc calls (operator new's and Eigen's
// included) while a per-frame path runs, for the tests that it allocates
// nothing. The counting malloc is in allocation_counter.cc, in its own library
// (mc_test_allocation_counter) linked only into the allocation tests.

#include <cstdlib>
#include <functional>

namespace mc::test {

#if defined(__SANITIZE_ADDRESS__) || !defined(__GLIBC__)
inline constexpr bool kCanCountAllocations = false;  // the sanitizer owns malloc
#else
inline constexpr bool kCanCountAllocations = true;
#endif

// Counts from construction until Stop(), which returns the count (always 0
// where kCanCountAllocations is false).
class AllocationCounter {
 public:
  AllocationCounter();
  long Stop();
};

// The allocations made while `body` runs.
long CountAllocations(const std::function<void()>& body);

}  // namespace mc::test
