#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace mc::h5 {

// Compresses one chunk in-process for Dataset::WriteChunk into a dataset whose
// only filter is deflate (H5Pset_deflate): zlib's compress2 writes exactly the
// stream HDF5's deflate filter reads back, so any HDF5 reader (h5py, h5dump,
// MATLAB) reads the chunk. Returns the filter mask to pass to WriteChunk: 0
// when `out` holds the compressed chunk, 1 (deflate skipped for this chunk)
// when compression would not make it smaller and `out` holds the raw bytes.
uint32_t DeflateChunk(const void* data, size_t size, int level, std::vector<uint8_t>* out);

}  // namespace mc::h5
