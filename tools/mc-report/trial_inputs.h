#pragma once

// The stage files of one trial that a report reads, checked to belong
// together (same frames, same rate).

#include <optional>
#include <string>
#include <vector>

#include "formats/stage/centroids_file.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/trial_info.h"

namespace mc {

struct InputFile {
  std::string path;
  FileKind kind = FileKind::kFrames;
  Provenance provenance;
};

struct TrialInputs {
  std::string trial_name;  // the first file's name without ".<kind>.h5"
  TrialInfo trial;         // frames and rate (shared); calibration and model of the latest stage
  std::vector<InputFile> files;  // in the order given
  // At most one of each kind (the frames file only gives its trial info).
  std::optional<CentroidsData> centroids;
  std::optional<PointsData> points;
  std::optional<LabelsData> labels;
  std::optional<PoseData> pose;
  bool has_frames_file = false;

  int64_t num_frames() const { return static_cast<int64_t>(trial.frame_index.size()); }
};

// Reads every file (any stage kind, each kind at most once). Throws
// InputError naming the file when one is not a stage file or is broken, and
// naming both files when two disagree on the frames (count, numbers) or the
// frame rate: they are then of different trials. Throws UsageError when a kind
// is given twice or `paths` is empty.
TrialInputs ReadTrialInputs(const std::vector<std::string>& paths);

// "centroids file (*.c2d.h5, mc-centroid)" and the like, for messages.
std::string DescribeKind(FileKind kind);

}  // namespace mc
