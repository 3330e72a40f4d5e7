// The HDF5 stage files (formats/stage) through the in-memory file image path
// that stdin input ("-") takes: every stage reader on the same image.

#include <span>

#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mc::fuzz::Expect([&] {
    const mc::h5::File file =
        mc::h5::File::OpenFromMemory(std::span<const uint8_t>(data, size), "fuzz.h5");
    mc::fuzz::Expect([&] { mc::ReadPose(file); });
    mc::fuzz::Expect([&] { mc::ReadLabels(file); });
    mc::fuzz::Expect([&] { mc::ReadPoints(file); });
    mc::fuzz::Expect([&] { mc::ReadCentroids(file); });
  });
  return 0;
}
