#pragma once

namespace mc {

// For a tool that runs once over a file and exits (the stages after the
// centroids): freed memory stays in the process for the next allocation.
// glibc serves each block over 128 KiB from a fresh mmap and trims the heap
// top past 128 KiB, so every array the stage reads, decodes, copies or
// writes is page-faulted in again; on this VM the faults were ~15 % of each
// small stage's CPU (README, Performance). Sets M_MMAP_THRESHOLD to 64 MiB and
// M_TRIM_THRESHOLD to 256 MiB (mallopt): at most that much freed memory is
// kept. It also reserves the heap's first 64 MiB at once with transparent
// huge pages asked for (madvise MADV_HUGEPAGE; Debian's THP setting
// "madvise") and puts worker threads' allocations there too (one malloc
// arena): a fault then backs 2 MiB instead of 4 KiB, and the stages'
// page faults fell ~2-4x (README, Performance). Call it first in main; a
// long-running tool (mc-record) should not.
void KeepFreedMemoryForReuse();

}  // namespace mc
