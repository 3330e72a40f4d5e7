#pragma once

// mc.pose (*.pose.h5), written by mc-solve (and mc-import): the subject's
// generalized coordinates q per frame with the fit's residuals
// (formats/SPEC.md, "Pose file"). With the model YAML in /model it is all
// mc-export needs.

#include <cstdint>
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

inline constexpr uint32_t kPoseConverged = 1;      // the solver met its tolerance
inline constexpr uint32_t kPoseHitLimit = 2;       // some coordinate is at a joint limit
inline constexpr uint32_t kPoseTooFewMarkers = 4;  // too few markers: held by the prior
inline constexpr uint32_t kPoseRecoveredFlip = 8;  // recovered from a flipped (mirror) solution
inline constexpr uint32_t kPoseFailed = 16;        // no usable pose (q is NaN)

struct PoseData {
  TrialInfo trial;
  std::vector<std::string> coordinate_names;          // DOF, "<link>.<name>" (SPEC: subject model)
  int num_frames = 0;                                 // T, equal to trial.frame_index.size()
  std::vector<double> q;                              // T*DOF (m, rad)
  std::vector<float> residual_rms_m, residual_max_m;  // T, marker fit residuals
  std::vector<float> marker_residual_m;               // T*M, NaN when the marker is missing
  std::vector<std::string> marker_names;              // M
  std::vector<uint32_t> status;                       // T, kPose* bits

  int num_coordinates() const { return static_cast<int>(coordinate_names.size()); }
  int num_markers() const { return static_cast<int>(marker_names.size()); }
  std::span<const double> Q(int64_t frame) const {
    return std::span<const double>(q).subspan(frame * num_coordinates(), num_coordinates());
  }
};

// Writes the file atomically (truth optional); inconsistent data are a bug of
// the caller (MC_CHECK).
void WritePoseFile(const std::string& path, const PoseData& data, const Provenance& provenance,
                   const TruthData* truth = nullptr);
// Reads and validates; throws InputError naming the file and the dataset.
PoseData ReadPoseFile(const std::string& path);

void WritePose(h5::File& file, const PoseData& data, const Provenance& provenance,
               const TruthData* truth = nullptr);
PoseData ReadPose(const h5::File& file);

}  // namespace mc
