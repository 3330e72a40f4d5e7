#pragma once

// Checks of an HDF5 file image that guard against defects of the HDF5
// library itself (Debian 12's 1.10.8), which would otherwise hang a reader.

#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace mc::h5 {

// A damaged global heap collection ("GCOL", where variable-length strings
// live), found by fuzzing: a free-space object of size 0 makes HDF5 1.10.8's
// heap loader loop forever on the first string read. Returns the byte offset
// and what is wrong for the first collection whose objects do not tile it
// (objects of 16-byte headers and 8-byte-padded data, a free-space object of
// at least its header, all inside the collection and the image), else
// nullopt. Collections are found by their signature and version 1 header.
struct DamagedPlace {
  int64_t byte = 0;
  std::string problem;
};
std::optional<DamagedPlace> FindDamagedGlobalHeap(std::span<const uint8_t> image);

}  // namespace mc::h5
