#pragma once

// mc.labels (*.labels.h5), written by mc-label (and mc-import): the labeled
// marker trajectories, the points left unlabeled, and the labeler's tracking
// pose (formats/SPEC.md, "Labels file").

#include <Eigen/Core>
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

inline constexpr uint8_t kLabelMeasured = 1;    // position from a measured point
inline constexpr uint8_t kLabelPredicted = 2;   // position predicted (gap filled)
inline constexpr uint8_t kLabelReacquired = 4;  // first frame seen again after a gap
inline constexpr uint8_t kLabelRelabeled = 8;   // the label was exchanged with another marker's

struct LabelsData {
  TrialInfo trial;
  std::vector<std::string> marker_names;   // M
  int num_frames = 0;                      // T, equal to trial.frame_index.size()
  std::vector<double> position;            // T*M*3 row-major, m, world frame; NaN when unseen
  std::vector<float> confidence;           // T*M, 0..1 (NaN when unseen)
  std::vector<uint8_t> flags;              // T*M, kLabel* bits (0: unseen)
  std::vector<int32_t> point_index;        // T*M: index into that frame's points, -1 none
  std::vector<int64_t> unlabeled_offsets;  // T + 1
  std::vector<Eigen::Vector3d> unlabeled_position;  // U, m, points left without a label
  std::vector<double> tracking_pose;  // T*tracking_dof: the labeler's pose q; may be empty
  int tracking_dof = 0;               // 0 when tracking_pose is empty

  int num_markers() const { return static_cast<int>(marker_names.size()); }
  int64_t Slot(int64_t frame, int marker) const { return frame * num_markers() + marker; }
  Eigen::Vector3d Position(int64_t frame, int marker) const {
    const double* p = &position[3 * Slot(frame, marker)];
    return Eigen::Vector3d(p[0], p[1], p[2]);
  }
  IndexRange Unlabeled(int64_t frame) const {
    return {unlabeled_offsets[frame], unlabeled_offsets[frame + 1]};
  }
};

// Writes the file atomically (truth optional); inconsistent data are a bug of
// the caller (MC_CHECK).
void WriteLabelsFile(const std::string& path, const LabelsData& data, const Provenance& provenance,
                     const TruthData* truth = nullptr);
// Reads and validates; throws InputError naming the file and the dataset.
LabelsData ReadLabelsFile(const std::string& path);

void WriteLabels(h5::File& file, const LabelsData& data, const Provenance& provenance,
                 const TruthData* truth = nullptr);
LabelsData ReadLabels(const h5::File& file);

}  // namespace mc
