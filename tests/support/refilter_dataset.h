#pragma once

// Rewrites one dataset of an HDF5 file as stored through another filter, as
// `h5repack -f PATH:UD=ID,0,0` would: the filter-availability tests (plugins
// off in the statically linked tools, a plugin missing) read it back.

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "formats/hdf5/handle.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/hdf5/lz4_chunk.h"

namespace mc::test {

// Replaces `dataset` of the closed file `path` by the same values in one chunk
// through filter `filter_id` (optional, so HDF5 creates it without the
// filter's plugin). LZ4 (h5::kLz4FilterId) chunks are encoded in
// hdf5-filter-plugin's layout, so a reader with the plugin reads the same
// values; any other id gets the raw bytes (for a filter that exists nowhere).
inline void StoreThroughFilter(const std::string& path, const std::string& dataset, int filter_id) {
  h5::File file = h5::File::Open(path, h5::File::Mode::kReadWrite);
  h5::Dims dims;
  h5::DatatypeHandle type;
  std::vector<uint8_t> bytes;
  {
    const h5::Dataset old = file.OpenDataset(dataset);
    dims = old.dims();
    type = old.StoredType();
    bytes.resize(old.ElementCount() * H5Tget_size(type.get()));
    ASSERT_GE(H5Dread(old.id(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()), 0)
        << path << ": " << dataset;
  }
  ASSERT_FALSE(dims.empty() || bytes.empty()) << dataset << ": a non-empty array is needed";
  file.Delete(dataset);
  h5::DataspaceHandle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  h5::PropertyListHandle create(H5Pcreate(H5P_DATASET_CREATE));
  ASSERT_GE(H5Pset_chunk(create.get(), static_cast<int>(dims.size()), dims.data()), 0);
  ASSERT_GE(H5Pset_filter(create.get(), static_cast<H5Z_filter_t>(filter_id), H5Z_FLAG_OPTIONAL, 0,
                          nullptr),
            0);
  {
    h5::DatasetHandle created(H5Dcreate2(file.id(), dataset.c_str(), type.get(), space.get(),
                                         H5P_DEFAULT, create.get(), H5P_DEFAULT));
    ASSERT_TRUE(created.valid()) << dataset;
  }
  {
    h5::Dataset rewritten = file.OpenDataset(dataset);
    const h5::Dims origin(dims.size(), 0);
    if (filter_id == h5::kLz4FilterId) {
      h5::Lz4ChunkEncoder encoder(bytes.size());
      uint32_t mask = 0;
      const std::span<const uint8_t> chunk = encoder.Encode(bytes.data(), bytes.size(), &mask);
      // Bytes LZ4 cannot shrink are stored with the filter skipped, and any
      // reader would read them without it.
      ASSERT_EQ(mask, 0u) << dataset << ": LZ4 does not shrink it; pick a dataset that compresses";
      rewritten.WriteChunk(origin, chunk.data(), chunk.size(), mask);
    } else {
      rewritten.WriteChunk(origin, bytes.data(), bytes.size(), 0);
    }
  }
  file.Close();
}

}  // namespace mc::test
