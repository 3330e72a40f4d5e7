#pragma once

// What the recorder does to an image before it is written: zero the pixels
// under a threshold (--sparse T: marker images are dark, and the sensor noise
// under T is what keeps them from compressing); the LZ4 chunks themselves are
// formats/hdf5/lz4_chunk.h.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace mc {

// Sets every pixel below `threshold` to 0, in place (`bytes_per_pixel` 1 or
// 2, native byte order). Pixels at or above it are untouched.
void ZeroPixelsBelow(void* pixels, size_t count, int bytes_per_pixel, int threshold);

}  // namespace mc
