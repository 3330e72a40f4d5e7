#include "formats/stage/points_file.h"

#include <limits>

#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/stage_internal.h"

namespace mc {
namespace {

using namespace stage_internal;  // NOLINT: the helpers of this file family

static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "Vector3d must be 3 packed doubles");

MaybeProblem FindProblem(const PointsData& data) {
  MC_RETURN_IF_PROBLEM(CheckTrial(data.trial));
  size_t points = data.position.size();
  size_t rays = data.ray_camera.size();
  MC_RETURN_IF_PROBLEM(CheckNames("/camera_ids", data.camera_ids));
  MC_RETURN_IF_PROBLEM(CheckOffsets("/points/offsets", data.offsets, data.trial.frame_index.size(),
                                    points, "/points/position"));
  MC_RETURN_IF_PROBLEM(
      CheckCount("/points/residual_px", data.residual_px.size(), points, "one per point"));
  MC_RETURN_IF_PROBLEM(
      CheckCount("/points/ray_distance_m", data.ray_distance_m.size(), points, "one per point"));
  MC_RETURN_IF_PROBLEM(
      CheckOffsets("/points/ray_offsets", data.ray_offsets, points, rays, "/points/ray_camera"));
  MC_RETURN_IF_PROBLEM(
      CheckCount("/points/ray_centroid", data.ray_centroid.size(), rays, "one per ray"));
  MC_RETURN_IF_PROBLEM(CheckRange("/points/ray_camera", data.ray_camera, 0,
                                  static_cast<int64_t>(data.camera_ids.size()),
                                  "an index into /camera_ids"));
  MC_RETURN_IF_PROBLEM(CheckRange("/points/ray_centroid", data.ray_centroid, 0,
                                  std::numeric_limits<int32_t>::max(), "a centroid index"));
  if (!data.outside_volume.empty()) {
    MC_RETURN_IF_PROBLEM(CheckCount("/points/outside_volume", data.outside_volume.size(),
                                    data.trial.frame_index.size(), "one per frame"));
    MC_RETURN_IF_PROBLEM(CheckRange("/points/outside_volume", data.outside_volume, 0,
                                    std::numeric_limits<int32_t>::max(), "a count"));
  }
  return std::nullopt;
}

}  // namespace

void WritePoints(h5::File& file, const PointsData& data, const Provenance& provenance,
                 const TruthData* truth) {
  CheckForWrite(FindProblem(data), "WritePoints");
  WriteHeader(file, FileKind::kPoints, provenance, data.trial);
  hsize_t points = data.position.size();
  hsize_t rays = data.ray_camera.size();
  file.WriteStringList("/camera_ids", data.camera_ids);
  WriteArray<int64_t>(file, "/points/offsets", data.offsets, {data.offsets.size()});
  file.WriteDataset<double>(
      "/points/position",
      std::span<const double>(reinterpret_cast<const double*>(data.position.data()), 3 * points),
      {points, 3}, BulkOptions());
  WriteArray<float>(file, "/points/residual_px", data.residual_px, {points});
  WriteArray<float>(file, "/points/ray_distance_m", data.ray_distance_m, {points});
  WriteArray<int64_t>(file, "/points/ray_offsets", data.ray_offsets, {data.ray_offsets.size()});
  WriteArray<int32_t>(file, "/points/ray_camera", data.ray_camera, {rays});
  WriteArray<int32_t>(file, "/points/ray_centroid", data.ray_centroid, {rays});
  if (!data.outside_volume.empty()) {
    WriteArray<int32_t>(file, "/points/outside_volume", data.outside_volume,
                        {data.outside_volume.size()});
  }
  if (truth != nullptr) {
    WriteTruth(file, *truth,
               {static_cast<int64_t>(data.trial.frame_index.size()), std::nullopt, points});
  }
}

PointsData ReadPoints(const h5::File& file) {
  RequireKind(file, FileKind::kPoints);
  PointsData data;
  data.trial = ReadTrial(file);
  data.camera_ids = file.ReadStringList("/camera_ids");
  data.offsets = file.ReadDataset<int64_t>("/points/offsets", {data.num_frames() + 1});
  h5::Dims dims;
  std::vector<double> position =
      file.ReadDataset<double>("/points/position", {h5::kAnyDim, 3}, &dims);
  int64_t points = static_cast<int64_t>(dims[0]);
  data.position.resize(points);
  for (int64_t i = 0; i < points; ++i) {
    data.position[i] = Eigen::Vector3d(position[3 * i], position[3 * i + 1], position[3 * i + 2]);
  }
  data.residual_px = file.ReadDataset<float>("/points/residual_px", {points});
  data.ray_distance_m = file.ReadDataset<float>("/points/ray_distance_m", {points});
  data.ray_offsets = file.ReadDataset<int64_t>("/points/ray_offsets", {points + 1});
  data.ray_camera = file.ReadDataset<int32_t>("/points/ray_camera", {h5::kAnyDim});
  int64_t rays = static_cast<int64_t>(data.ray_camera.size());
  data.ray_centroid = file.ReadDataset<int32_t>("/points/ray_centroid", {rays});
  if (file.Exists("/points/outside_volume")) {
    data.outside_volume = file.ReadDataset<int32_t>("/points/outside_volume", {data.num_frames()});
  }
  ThrowIfProblem(file, FindProblem(data));
  return data;
}

void WritePointsFile(const std::string& path, const PointsData& data, const Provenance& provenance,
                     const TruthData* truth) {
  WriteAtomically(path, [&](h5::File& file) { WritePoints(file, data, provenance, truth); });
}

PointsData ReadPointsFile(const std::string& path) { return ReadPoints(OpenForReading(path)); }

}  // namespace mc
