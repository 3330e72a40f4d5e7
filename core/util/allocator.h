#pragma once

namespace mc {

// For a tool that runs once over a file and exits (mc-centroid and the
// stages after it): freed memory stays in the process for the next allocation.
// glibc serves each block over 128 KiB from a fresh mmap and trims the heap
// top past 128 KiB, so every array the stage reads, decodes, copies or
// writes is page-faulted in again; on this VM the faults were ~15 % of each
// small stage's CPU (README, Performance). Sets M_MMAP_THRESHOLD to 64 MiB and
// M_TRIM_THRESHOLD to 256 MiB (mallopt): at most that much freed memory is
// kept. It also reserves the heap's next 64 MiB at once, from a 2 MiB
// boundary, with transparent huge pages asked for (madvise MADV_HUGEPAGE;
// Debian's THP setting is "madvise"), and puts worker threads' allocations
// there too (one malloc arena): a fault then backs 2 MiB instead of 4 KiB,
// and the chain's stages took 5-15x fewer page faults (README, Performance).
// Nothing changes under AddressSanitizer or where THP is off. Call it first
// in main; a long-running tool (mc-record) should not.
void KeepFreedMemoryForReuse();

}  // namespace mc
