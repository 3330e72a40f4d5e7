#include "formats/stage/labels_file.h"

#include <limits>

#include "core/util/error.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/stage_internal.h"

namespace mc {
namespace {

using namespace stage_internal;  // NOLINT: the helpers of this file family

MaybeProblem FindProblem(const LabelsData& data) {
  MC_RETURN_IF_PROBLEM(CheckTrial(data.trial));
  if (data.num_frames < 0 ||
      static_cast<size_t>(data.num_frames) != data.trial.frame_index.size()) {
    return Problem{"/frame_index", "has " + std::to_string(data.trial.frame_index.size()) +
                                       " frames, but the labels have " +
                                       std::to_string(data.num_frames)};
  }
  size_t frames = static_cast<size_t>(data.num_frames);
  size_t slots = frames * data.marker_names.size();
  MC_RETURN_IF_PROBLEM(CheckNames("/labels/marker_names", data.marker_names));
  MC_RETURN_IF_PROBLEM(
      CheckCount("/labels/position", data.position.size(), 3 * slots, "frames × markers × 3"));
  MC_RETURN_IF_PROBLEM(
      CheckCount("/labels/confidence", data.confidence.size(), slots, "frames × markers"));
  MC_RETURN_IF_PROBLEM(CheckCount("/labels/flags", data.flags.size(), slots, "frames × markers"));
  MC_RETURN_IF_PROBLEM(
      CheckCount("/labels/point_index", data.point_index.size(), slots, "frames × markers"));
  MC_RETURN_IF_PROBLEM(
      CheckRange("/labels/flags", data.flags, 0, 16, "a combination of the kLabel* bits"));
  MC_RETURN_IF_PROBLEM(CheckRange("/labels/point_index", data.point_index, -1,
                                  std::numeric_limits<int32_t>::max(), "a point index or -1"));
  MC_RETURN_IF_PROBLEM(CheckOffsets("/labels/unlabeled_offsets", data.unlabeled_offsets, frames,
                                    data.unlabeled_position.size(), "/labels/unlabeled_position"));
  if (data.tracking_dof < 0) {
    return Problem{"/labels/tracking_pose",
                   "has " + std::to_string(data.tracking_dof) + " coordinates per frame"};
  }
  MC_RETURN_IF_PROBLEM(CheckCount("/labels/tracking_pose", data.tracking_pose.size(),
                                  frames * static_cast<size_t>(data.tracking_dof),
                                  "frames × tracking_dof"));
  return std::nullopt;
}

}  // namespace

void WriteLabels(h5::File& file, const LabelsData& data, const Provenance& provenance,
                 const TruthData* truth) {
  CheckForWrite(FindProblem(data), "WriteLabels");
  WriteHeader(file, FileKind::kLabels, provenance, data.trial);
  hsize_t frames = static_cast<hsize_t>(data.num_frames);
  hsize_t markers = data.marker_names.size();
  file.WriteStringList("/labels/marker_names", data.marker_names);
  WriteArray<double>(file, "/labels/position", data.position, {frames, markers, 3});
  WriteArray<float>(file, "/labels/confidence", data.confidence, {frames, markers});
  WriteArray<uint8_t>(file, "/labels/flags", data.flags, {frames, markers});
  WriteArray<int32_t>(file, "/labels/point_index", data.point_index, {frames, markers});
  WriteArray<int64_t>(file, "/labels/unlabeled_offsets", data.unlabeled_offsets,
                      {data.unlabeled_offsets.size()});
  hsize_t unlabeled = data.unlabeled_position.size();
  file.WriteDataset<double>(
      "/labels/unlabeled_position",
      std::span<const double>(reinterpret_cast<const double*>(data.unlabeled_position.data()),
                              3 * unlabeled),
      {unlabeled, 3}, BulkOptions());
  if (data.tracking_dof > 0) {
    WriteArray<double>(file, "/labels/tracking_pose", data.tracking_pose,
                       {frames, static_cast<hsize_t>(data.tracking_dof)});
  }
  if (truth != nullptr) {
    WriteTruth(file, *truth, {data.num_frames, std::nullopt, std::nullopt});
  }
}

LabelsData ReadLabels(const h5::File& file) {
  RequireKind(file, FileKind::kLabels);
  LabelsData data;
  data.trial = ReadTrial(file);
  int64_t frames = static_cast<int64_t>(data.trial.frame_index.size());
  if (frames > std::numeric_limits<int>::max()) {
    throw InputError(file.name(), "/frame_index", "has more frames than a labels file can hold");
  }
  data.num_frames = static_cast<int>(frames);
  data.marker_names = file.ReadStringList("/labels/marker_names");
  int64_t markers = data.num_markers();
  data.position = file.ReadDataset<double>("/labels/position", {frames, markers, 3});
  data.confidence = file.ReadDataset<float>("/labels/confidence", {frames, markers});
  data.flags = file.ReadDataset<uint8_t>("/labels/flags", {frames, markers});
  data.point_index = file.ReadDataset<int32_t>("/labels/point_index", {frames, markers});
  data.unlabeled_offsets = file.ReadDataset<int64_t>("/labels/unlabeled_offsets", {frames + 1});
  h5::Dims dims;
  std::vector<double> unlabeled =
      file.ReadDataset<double>("/labels/unlabeled_position", {h5::kAnyDim, 3}, &dims);
  data.unlabeled_position.resize(dims[0]);
  for (size_t i = 0; i < dims[0]; ++i) {
    data.unlabeled_position[i] =
        Eigen::Vector3d(unlabeled[3 * i], unlabeled[3 * i + 1], unlabeled[3 * i + 2]);
  }
  if (file.Exists("/labels/tracking_pose")) {
    data.tracking_pose =
        file.ReadDataset<double>("/labels/tracking_pose", {frames, h5::kAnyDim}, &dims);
    data.tracking_dof = static_cast<int>(dims[1]);
  }
  ThrowIfProblem(file, FindProblem(data));
  return data;
}

void WriteLabelsFile(const std::string& path, const LabelsData& data, const Provenance& provenance,
                     const TruthData* truth) {
  WriteAtomically(path, [&](h5::File& file) { WriteLabels(file, data, provenance, truth); });
}

LabelsData ReadLabelsFile(const std::string& path) { return ReadLabels(OpenForReading(path)); }

}  // namespace mc
