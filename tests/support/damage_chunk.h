#pragma once

// Damages one stored chunk of an HDF5 dataset on disk, as a failing disk or
// an interrupted copy would: the damaged-frame tests of the frames file and of
// mc-centroid read it back.

#include <gtest/gtest.h>

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "formats/hdf5/hdf5_file.h"

namespace mc::test {

// Overwrites the middle third of the chunk of `dataset` in the file `path`
// that starts at `chunk_offset` with junk bytes (its compressed stream no
// longer decodes). The file must be closed.
inline void DamageChunk(const std::string& path, const std::string& dataset,
                        const h5::Dims& chunk_offset) {
  haddr_t address = 0;
  hsize_t size = 0;
  {
    h5::File file = h5::File::Open(path);
    std::optional<h5::ChunkInfo> chunk = file.OpenDataset(dataset).ChunkAt(chunk_offset);
    ASSERT_TRUE(chunk.has_value()) << path << ": " << dataset << " has no such chunk";
    address = chunk->address;
    size = chunk->size;
  }
  std::FILE* file = std::fopen(path.c_str(), "r+b");
  ASSERT_NE(file, nullptr) << path;
  std::fseek(file, static_cast<long>(address + size / 3), SEEK_SET);
  const std::vector<char> junk(size / 3, 0x5A);
  std::fwrite(junk.data(), 1, junk.size(), file);
  std::fclose(file);
}

}  // namespace mc::test
