#pragma once

// mc.centroids (*.c2d.h5), written by mc-centroid: the 2D blobs of every
// camera in every frame (formats/SPEC.md, "Centroids file").

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "formats/stage/provenance.h"
#include "formats/stage/trial_info.h"
#include "formats/stage/truth.h"

namespace mc {

namespace h5 {
class File;
}  // namespace h5

inline constexpr uint32_t kCentroidSaturated = 1;  // some pixel at the sensor's maximum
inline constexpr uint32_t kCentroidClipped = 2;    // the blob touches the image border
inline constexpr uint32_t kCentroidSplit = 4;      // split from a merged blob

struct Centroid {
  float x = 0, y = 0;       // px, distorted image coordinates (SPEC: pixel convention)
  float area = 0;           // px², pixels in the blob
  float peak = 0;           // the brightest pixel value
  float sum_intensity = 0;  // sum of the pixel values above the threshold
  float radius = 0;         // px, equivalent radius
  float roundness = 0;      // 0..1, 1 for a disc
  uint32_t flags = 0;       // kCentroid* bits
};

struct CentroidsData {
  TrialInfo trial;
  std::vector<std::string> camera_ids;          // C
  std::vector<std::array<int, 2>> image_sizes;  // C × {width, height} px
  // T*C + 1 offsets into `centroids`; row = frame * C + camera (CSR).
  std::vector<int64_t> offsets;
  std::vector<Centroid> centroids;  // N
  std::vector<uint8_t> status;      // T*C FrameStatus values

  int64_t num_frames() const { return static_cast<int64_t>(trial.frame_index.size()); }
  int num_cameras() const { return static_cast<int>(camera_ids.size()); }
  int64_t Row(int64_t frame, int camera) const { return frame * num_cameras() + camera; }
  IndexRange Indices(int64_t frame, int camera) const {
    int64_t row = Row(frame, camera);
    return {offsets[row], offsets[row + 1]};
  }
  std::span<const Centroid> Range(int64_t frame, int camera) const {
    IndexRange range = Indices(frame, camera);
    return std::span<const Centroid>(centroids).subspan(range.begin, range.size());
  }
  FrameStatus Status(int64_t frame, int camera) const {
    return static_cast<FrameStatus>(status[Row(frame, camera)]);
  }
};

// Writes the file atomically; `truth`, when given, goes to /truth. Data that
// break the file's rules (sizes, offsets) are a bug of the caller: MC_CHECK.
// `threads` > 1 deflates the arrays on that many threads (the same file
// contents; mc-centroid, whose write was ~6 % of its work on one thread).
void WriteCentroidsFile(const std::string& path, const CentroidsData& data,
                        const Provenance& provenance, const TruthData* truth = nullptr,
                        int threads = 1);

// What a read fills in of each centroid.
enum class CentroidFields {
  kAll,
  // x, y and radius; the other members stay 0 and their arrays are not read
  // (what triangulation needs: each other array cost mc-triangulate ~1 % of
  // its run to read).
  kPositionAndRadius,
};

// Reads and validates; throws InputError naming the file and the dataset.
CentroidsData ReadCentroidsFile(const std::string& path,
                                CentroidFields fields = CentroidFields::kAll);

// The same on an open file (in memory, for stdin/stdout).
void WriteCentroids(h5::File& file, const CentroidsData& data, const Provenance& provenance,
                    const TruthData* truth = nullptr);
CentroidsData ReadCentroids(const h5::File& file, CentroidFields fields = CentroidFields::kAll);

}  // namespace mc
