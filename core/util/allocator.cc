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

// Under AddressSanitizer malloc is not glibc's: nothing to arrange (and a
// filler would be reported as a leak).
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kGlibcMalloc = false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kGlibcMalloc = false;
#else
constexpr bool kGlibcMalloc = true;
#endif
#else
constexpr bool kGlibcMalloc = true;
#endif

// The filler below, kept reachable.
void* heap_filler = nullptr;

// Grows the heap once by kHeapReserveBytes (address space only: pages are
// backed when first touched) and asks for transparent huge pages there. A
// huge page needs a 2 MiB-aligned range no page of which was touched yet:
// the heap's current end is not aligned, so a filler block, never freed nor
// touched past its header, takes the heap up to the next boundary, and every
// later allocation from the heap's top lies above it. (Without the filler
// the small stages' few MiB fell below the first boundary, in 4 KiB pages.)
void ReserveHugePageHeap() {
#ifdef __GLIBC__
  if (!kGlibcMalloc || heap_filler != nullptr) return;
  if (mallopt(M_TOP_PAD, static_cast<int>(kHeapReserveBytes)) == 0) return;
  const uintptr_t heap_end = reinterpret_cast<uintptr_t>(sbrk(0));
  // The top chunk (glibc: its header, then free space up to heap_end); the
  // next block from it starts at its header.
  const uintptr_t top = heap_end - mallinfo2().keepcost;
  const uintptr_t begin = (heap_end + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  // A block of chunk size begin - 16 - top: the next block's header at
  // begin - 16, its data from `begin`. glibc rounds a request of n bytes up
  // to (n + 8) in 16s, so n = size - 8. Larger than the top chunk: the heap
  // grows by it plus M_TOP_PAD.
  const size_t filler_chunk = begin - 16 - top;
  if (heap_end != static_cast<uintptr_t>(-1) && top % 16 == 0 && filler_chunk >= 64) {
    heap_filler = std::malloc(filler_chunk - 8);
    const uintptr_t grown_end = reinterpret_cast<uintptr_t>(sbrk(0));
    const uintptr_t end = grown_end & ~(kHugePageBytes - 1);
    // madvise fails harmlessly where THP is off ("never") or unsupported.
    if (reinterpret_cast<uintptr_t>(heap_filler) == top + 16 && end > begin) {
      madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
    }
    // The filler stays allocated: its pages past the header are never
    // touched (no memory, only address space).
  }
  // Later growth in the usual steps (only this first reserve is advised).
  mallopt(M_TOP_PAD, 128 << 10);
#endif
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
