#include "core/util/allocator.h"

#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>

namespace mc {
namespace {

constexpr uintptr_t kHugePageBytes = uintptr_t{2} << 20;  // x86-64's transparent huge page
constexpr size_t kHeapReserveBytes = size_t{64} << 20;

// Grows the heap once by kHeapReserveBytes (address space only: pages are
// backed when first touched) and asks for transparent huge pages there.
void ReserveHugePageHeap() {
  if (mallopt(M_TOP_PAD, static_cast<int>(kHeapReserveBytes)) == 0) return;
  const uintptr_t old_top = reinterpret_cast<uintptr_t>(sbrk(0));
  // Served from the heap (below M_MMAP_THRESHOLD): the heap grows by it
  // plus M_TOP_PAD; freed at once, it returns to the top (no trim below
  // M_TRIM_THRESHOLD).
  void* probe = std::malloc(size_t{1} << 20);
  const uintptr_t new_top = reinterpret_cast<uintptr_t>(sbrk(0));
  const uintptr_t begin = (old_top + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const uintptr_t end = new_top & ~(kHugePageBytes - 1);
  // madvise fails harmlessly where THP is off ("never") or unsupported.
  if (probe != nullptr && old_top != static_cast<uintptr_t>(-1) && end > begin) {
    madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  }
  std::free(probe);
  // Later growth in the usual steps (only this first reserve is advised).
  mallopt(M_TOP_PAD, 128 << 10);
}

}  // namespace

void KeepFreedMemoryForReuse() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  // Worker threads allocate from the main heap too (no per-thread arenas of
  // 4 KiB pages), so that their buffers land in the huge pages as well.
  mallopt(M_ARENA_MAX, 1);
  ReserveHugePageHeap();
}

}  // namespace mc
