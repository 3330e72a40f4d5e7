#include "formats/stage/pose_file.h"

#include <limits>

#include "core/util/error.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/stage_internal.h"

namespace mc {
namespace {

using namespace stage_internal;  // NOLINT: the helpers of this file family

MaybeProblem FindProblem(const PoseData& data) {
  MC_RETURN_IF_PROBLEM(CheckTrial(data.trial));
  if (data.num_frames < 0 ||
      static_cast<size_t>(data.num_frames) != data.trial.frame_index.size()) {
    return Problem{"/frame_index", "has " + std::to_string(data.trial.frame_index.size()) +
                                       " frames, but the pose has " +
                                       std::to_string(data.num_frames)};
  }
  size_t frames = static_cast<size_t>(data.num_frames);
  MC_RETURN_IF_PROBLEM(CheckNames("/pose/coordinate_names", data.coordinate_names));
  MC_RETURN_IF_PROBLEM(CheckNames("/pose/marker_names", data.marker_names));
  MC_RETURN_IF_PROBLEM(CheckCount("/pose/q", data.q.size(), frames * data.coordinate_names.size(),
                                  "frames × coordinates"));
  MC_RETURN_IF_PROBLEM(
      CheckCount("/pose/residual_rms_m", data.residual_rms_m.size(), frames, "one per frame"));
  MC_RETURN_IF_PROBLEM(
      CheckCount("/pose/residual_max_m", data.residual_max_m.size(), frames, "one per frame"));
  MC_RETURN_IF_PROBLEM(CheckCount("/pose/marker_residual_m", data.marker_residual_m.size(),
                                  frames * data.marker_names.size(), "frames × markers"));
  MC_RETURN_IF_PROBLEM(CheckCount("/pose/status", data.status.size(), frames, "one per frame"));
  MC_RETURN_IF_PROBLEM(
      CheckRange("/pose/status", data.status, 0, 32, "a combination of the kPose* bits"));
  return std::nullopt;
}

}  // namespace

void WritePose(h5::File& file, const PoseData& data, const Provenance& provenance,
               const TruthData* truth) {
  CheckForWrite(FindProblem(data), "WritePose");
  WriteHeader(file, FileKind::kPose, provenance, data.trial);
  hsize_t frames = static_cast<hsize_t>(data.num_frames);
  file.WriteStringList("/pose/coordinate_names", data.coordinate_names);
  file.WriteStringList("/pose/marker_names", data.marker_names);
  WriteArray<double>(file, "/pose/q", data.q, {frames, data.coordinate_names.size()});
  WriteArray<float>(file, "/pose/residual_rms_m", data.residual_rms_m, {frames});
  WriteArray<float>(file, "/pose/residual_max_m", data.residual_max_m, {frames});
  WriteArray<float>(file, "/pose/marker_residual_m", data.marker_residual_m,
                    {frames, data.marker_names.size()});
  WriteArray<uint32_t>(file, "/pose/status", data.status, {frames});
  if (truth != nullptr) {
    WriteTruth(file, *truth, {data.num_frames, std::nullopt, std::nullopt});
  }
}

PoseData ReadPose(const h5::File& file) {
  RequireKind(file, FileKind::kPose);
  PoseData data;
  data.trial = ReadTrial(file);
  int64_t frames = static_cast<int64_t>(data.trial.frame_index.size());
  if (frames > std::numeric_limits<int>::max()) {
    throw InputError(file.name(), "/frame_index", "has more frames than a pose file can hold");
  }
  data.num_frames = static_cast<int>(frames);
  data.coordinate_names = file.ReadStringList("/pose/coordinate_names");
  data.marker_names = file.ReadStringList("/pose/marker_names");
  data.q = file.ReadDataset<double>("/pose/q", {frames, data.num_coordinates()});
  data.residual_rms_m = file.ReadDataset<float>("/pose/residual_rms_m", {frames});
  data.residual_max_m = file.ReadDataset<float>("/pose/residual_max_m", {frames});
  data.marker_residual_m =
      file.ReadDataset<float>("/pose/marker_residual_m", {frames, data.num_markers()});
  data.status = file.ReadDataset<uint32_t>("/pose/status", {frames});
  ThrowIfProblem(file, FindProblem(data));
  return data;
}

void WritePoseFile(const std::string& path, const PoseData& data, const Provenance& provenance,
                   const TruthData* truth) {
  WriteAtomically(path, [&](h5::File& file) { WritePose(file, data, provenance, truth); });
}

PoseData ReadPoseFile(const std::string& path) { return ReadPose(OpenForReading(path)); }

}  // namespace mc
