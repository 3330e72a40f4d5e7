#include "formats/stage/centroids_file.h"

#include <utility>

#include "core/util/error.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/stage_internal.h"

namespace mc {
namespace {

using namespace stage_internal;  // NOLINT: the helpers of this file family

// The per-centroid float fields: dataset name and member.
struct FloatField {
  const char* path;
  float Centroid::*member;
  bool position_or_radius;  // read with CentroidFields::kPositionAndRadius too
};
constexpr FloatField kFloatFields[] = {
    {"/centroids/x", &Centroid::x, true},
    {"/centroids/y", &Centroid::y, true},
    {"/centroids/area", &Centroid::area, false},
    {"/centroids/peak", &Centroid::peak, false},
    {"/centroids/sum_intensity", &Centroid::sum_intensity, false},
    {"/centroids/radius", &Centroid::radius, true},
    {"/centroids/roundness", &Centroid::roundness, false},
};

// The rules of the header: trial, cameras, image sizes.
MaybeProblem FindHeaderProblem(const CentroidsData& data) {
  MC_RETURN_IF_PROBLEM(CheckTrial(data.trial));
  size_t cameras = data.camera_ids.size();
  MC_RETURN_IF_PROBLEM(CheckNames("/camera_ids", data.camera_ids));
  MC_RETURN_IF_PROBLEM(
      CheckCount("/image_size", data.image_sizes.size(), cameras, "one size per camera"));
  for (size_t c = 0; c < cameras; ++c) {
    if (data.image_sizes[c][0] <= 0 || data.image_sizes[c][1] <= 0) {
      return Problem{"/image_size", "camera " + data.camera_ids[c] + " has size " +
                                        std::to_string(data.image_sizes[c][0]) + "×" +
                                        std::to_string(data.image_sizes[c][1])};
    }
  }
  return std::nullopt;
}

MaybeProblem FindProblem(const CentroidsData& data) {
  MC_RETURN_IF_PROBLEM(FindHeaderProblem(data));
  const size_t frames = data.trial.frame_index.size();
  const size_t cameras = data.camera_ids.size();
  MC_RETURN_IF_PROBLEM(CheckOffsets("/centroids/offsets", data.offsets, frames * cameras,
                                    data.centroids.size(), "/centroids/x"));
  MC_RETURN_IF_PROBLEM(
      CheckCount("/centroids/status", data.status.size(), frames * cameras, "frames × cameras"));
  MC_RETURN_IF_PROBLEM(
      CheckRange("/centroids/status", data.status, 0, kMaxFrameStatus + 1, "a FrameStatus"));
  return std::nullopt;
}

// Provenance, trial, camera ids and image sizes.
void WriteCentroidsHeader(h5::File& file, const CentroidsData& data, const Provenance& provenance) {
  WriteHeader(file, FileKind::kCentroids, provenance, data.trial);
  file.WriteStringList("/camera_ids", data.camera_ids);
  std::vector<int32_t> sizes;
  for (const std::array<int, 2>& size : data.image_sizes) {
    sizes.push_back(size[0]);
    sizes.push_back(size[1]);
  }
  WriteArray<int32_t>(file, "/image_size", sizes, {data.camera_ids.size(), 2});
}

// The rest: offsets, the centroid columns, statuses, truth.
void WriteCentroidsBody(h5::File& file, const CentroidsData& data, const TruthData* truth) {
  hsize_t cameras = data.camera_ids.size();
  hsize_t count = data.centroids.size();
  WriteArray<int64_t>(file, "/centroids/offsets", data.offsets, {data.offsets.size()});
  std::vector<float> values(count);
  for (const FloatField& field : kFloatFields) {
    for (size_t i = 0; i < count; ++i) values[i] = data.centroids[i].*field.member;
    WriteArray<float>(file, field.path, values, {count});
  }
  std::vector<uint32_t> flags(count);
  for (size_t i = 0; i < count; ++i) flags[i] = data.centroids[i].flags;
  WriteArray<uint32_t>(file, "/centroids/flags", flags, {count});
  WriteArray<uint8_t>(file, "/centroids/status", data.status,
                      {data.trial.frame_index.size(), cameras});
  if (truth != nullptr) {
    WriteTruth(
        file, *truth,
        {static_cast<int64_t>(data.trial.frame_index.size()), data.centroids.size(), std::nullopt});
  }
}

}  // namespace

void WriteCentroids(h5::File& file, const CentroidsData& data, const Provenance& provenance,
                    const TruthData* truth) {
  CheckForWrite(FindProblem(data), "WriteCentroids");
  WriteCentroidsHeader(file, data, provenance);
  WriteCentroidsBody(file, data, truth);
}

CentroidsData ReadCentroids(const h5::File& file, CentroidFields fields) {
  const bool all = fields == CentroidFields::kAll;
  RequireKind(file, FileKind::kCentroids);
  CentroidsData data;
  data.trial = ReadTrial(file);
  int64_t frames = data.num_frames();
  data.camera_ids = file.ReadStringList("/camera_ids");
  int64_t cameras = data.num_cameras();
  std::vector<int32_t> sizes = file.ReadDataset<int32_t>("/image_size", {cameras, 2});
  for (int64_t c = 0; c < cameras; ++c)
    data.image_sizes.push_back({sizes[2 * c], sizes[2 * c + 1]});
  data.offsets = file.ReadDataset<int64_t>("/centroids/offsets", {frames * cameras + 1});
  h5::Dims dims;
  std::vector<float> x = file.ReadDataset<float>("/centroids/x", {h5::kAnyDim}, &dims);
  int64_t count = static_cast<int64_t>(dims[0]);
  data.centroids.resize(count);
  for (const FloatField& field : kFloatFields) {
    if (!all && !field.position_or_radius) continue;
    const std::vector<float> values =
        field.member == &Centroid::x ? std::move(x) : file.ReadDataset<float>(field.path, {count});
    for (int64_t i = 0; i < count; ++i) data.centroids[i].*field.member = values[i];
  }
  if (all) {
    std::vector<uint32_t> flags = file.ReadDataset<uint32_t>("/centroids/flags", {count});
    for (int64_t i = 0; i < count; ++i) data.centroids[i].flags = flags[i];
  }
  data.status = file.ReadDataset<uint8_t>("/centroids/status", {frames, cameras});
  ThrowIfProblem(file, FindProblem(data));
  return data;
}

void WriteCentroidsFile(const std::string& path, const CentroidsData& data,
                        const Provenance& provenance, const TruthData* truth, int threads) {
  WriteAtomically(
      path, [&](h5::File& file) { WriteCentroids(file, data, provenance, truth); }, threads);
}

CentroidsData ReadCentroidsFile(const std::string& path, CentroidFields fields) {
  return ReadCentroids(OpenForReading(path), fields);
}

}  // namespace mc
