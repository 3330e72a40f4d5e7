#include "tools/mc-report/trial_inputs.h"

#include <cmath>
#include <filesystem>

#include "core/util/error.h"

namespace mc {
namespace {

// ".c2d.h5" and the like: the suffix pipeline.mk and the tools use.
const char* KindSuffix(FileKind kind) {
  switch (kind) {
    case FileKind::kFrames:
      return ".frames.h5";
    case FileKind::kCentroids:
      return ".c2d.h5";
    case FileKind::kPoints:
      return ".m3d.h5";
    case FileKind::kLabels:
      return ".labels.h5";
    case FileKind::kPose:
      return ".pose.h5";
  }
  return ".h5";
}

std::string TrialNameOf(const std::string& path, FileKind kind) {
  std::string name = std::filesystem::path(path).filename().string();
  for (const std::string& suffix : {std::string(KindSuffix(kind)), std::string(".h5")}) {
    if (name.size() > suffix.size() && name.ends_with(suffix)) {
      return name.substr(0, name.size() - suffix.size());
    }
  }
  return name;
}

// Throws when `info` (of `path`) is not of the same trial as `first` (of
// `first_path`).
void CheckSameTrial(const std::string& first_path, const TrialInfo& first, const std::string& path,
                    const TrialInfo& info) {
  const std::string remedy =
      "give stage files of one trial (made from one another, e.g. TRIAL.m3d.h5 "
      "TRIAL.labels.h5 TRIAL.pose.h5)";
  if (info.frame_index.size() != first.frame_index.size()) {
    throw InputError(path, "/frame_index",
                     std::to_string(info.frame_index.size()) + " frames, but " + first_path +
                         " has " + std::to_string(first.frame_index.size()) +
                         ": the files are of different trials",
                     remedy);
  }
  for (size_t t = 0; t < info.frame_index.size(); ++t) {
    if (info.frame_index[t] != first.frame_index[t]) {
      throw InputError(path, "/frame_index[" + std::to_string(t) + "]",
                       "frame number " + std::to_string(info.frame_index[t]) + ", but " +
                           first_path + " has " + std::to_string(first.frame_index[t]) +
                           " there: the files are of different trials (or differently trimmed)",
                       remedy);
    }
  }
  if (std::abs(info.frame_rate_hz - first.frame_rate_hz) > 1e-9 * first.frame_rate_hz) {
    throw InputError(path, "attribute frame_rate_hz",
                     "frame rate " + std::to_string(info.frame_rate_hz) + " Hz, but " + first_path +
                         " has " + std::to_string(first.frame_rate_hz) + " Hz",
                     remedy);
  }
}

}  // namespace

std::string DescribeKind(FileKind kind) {
  switch (kind) {
    case FileKind::kFrames:
      return "frames file (*.frames.h5, mc-record or mc-synth)";
    case FileKind::kCentroids:
      return "centroids file (*.c2d.h5, mc-centroid)";
    case FileKind::kPoints:
      return "points file (*.m3d.h5, mc-triangulate)";
    case FileKind::kLabels:
      return "labels file (*.labels.h5, mc-label)";
    case FileKind::kPose:
      return "pose file (*.pose.h5, mc-solve)";
  }
  return "stage file";
}

TrialInputs ReadTrialInputs(const std::vector<std::string>& paths) {
  if (paths.empty()) throw UsageError("no input: give the stage files of one trial");
  TrialInputs inputs;
  // Calibration and model: the latest stage's wins (later stages carry the
  // calibration and model the work was done with).
  int calibration_rank = -1, model_rank = -1;
  for (const std::string& path : paths) {
    const FileKind kind = ReadFileKind(path);  // throws for a non-stage file
    const int rank = static_cast<int>(kind);
    for (const InputFile& other : inputs.files) {
      if (other.kind == kind) {
        throw UsageError(path + " and " + other.path + " are both a " + DescribeKind(kind) +
                         ": give at most one file of each stage");
      }
    }
    TrialInfo info;
    switch (kind) {
      case FileKind::kFrames:
        info = ReadTrialInfo(path);
        inputs.has_frames_file = true;
        break;
      case FileKind::kCentroids:
        inputs.centroids = ReadCentroidsFile(path);
        info = inputs.centroids->trial;
        break;
      case FileKind::kPoints:
        inputs.points = ReadPointsFile(path);
        info = inputs.points->trial;
        break;
      case FileKind::kLabels:
        inputs.labels = ReadLabelsFile(path);
        info = inputs.labels->trial;
        break;
      case FileKind::kPose:
        inputs.pose = ReadPoseFile(path);
        info = inputs.pose->trial;
        break;
    }
    if (inputs.files.empty()) {
      inputs.trial_name = TrialNameOf(path, kind);
      inputs.trial.frame_index = info.frame_index;
      inputs.trial.frame_rate_hz = info.frame_rate_hz;
    } else {
      CheckSameTrial(inputs.files.front().path, inputs.trial, path, info);
    }
    if (!info.calibration_yaml.empty() && rank > calibration_rank) {
      inputs.trial.calibration_yaml = info.calibration_yaml;
      calibration_rank = rank;
    }
    if (!info.model_yaml.empty() && rank > model_rank) {
      inputs.trial.model_yaml = info.model_yaml;
      model_rank = rank;
    }
    inputs.files.push_back({path, kind, ReadProvenance(path)});
  }
  return inputs;
}

}  // namespace mc
