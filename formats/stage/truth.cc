#include "formats/stage/truth.h"

#include <algorithm>
#include <limits>

#include "core/util/atomic_file.h"
#include "core/util/error.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/stage_internal.h"

namespace mc {
namespace {

using stage_internal::CheckCount;
using stage_internal::CheckNames;
using stage_internal::CheckOffsets;
using stage_internal::CheckRange;
using stage_internal::MaybeProblem;
using stage_internal::Problem;
using stage_internal::TruthContext;

MaybeProblem FindTruthProblem(const TruthData& truth, const TruthContext& context) {
  size_t markers = truth.marker_names.size();
  size_t frames = static_cast<size_t>(std::max(truth.num_frames, 0));
  size_t coordinates = truth.coordinate_names.size();
  size_t camera_frames = frames * truth.camera_ids.size();
  MC_RETURN_IF_PROBLEM(CheckNames("/truth/marker_names", truth.marker_names));
  MC_RETURN_IF_PROBLEM(CheckNames("/truth/coordinate_names", truth.coordinate_names));
  MC_RETURN_IF_PROBLEM(CheckNames("/truth/camera_ids", truth.camera_ids));
  bool per_frame =
      !truth.marker_position.empty() || !truth.q.empty() || !truth.projection_offsets.empty();
  if (truth.num_frames < 0 || (per_frame && truth.num_frames != context.num_frames)) {
    return Problem{"attribute 'num_frames' of /truth",
                   "is " + std::to_string(truth.num_frames) + ", but the file has " +
                       std::to_string(context.num_frames) + " frames"};
  }
  if (!truth.marker_position.empty()) {
    MC_RETURN_IF_PROBLEM(CheckCount("/truth/marker_position", truth.marker_position.size(),
                                    frames * markers * 3, "frames × markers × 3"));
  }
  if (!truth.q.empty()) {
    MC_RETURN_IF_PROBLEM(
        CheckCount("/truth/q", truth.q.size(), frames * coordinates, "frames × coordinates"));
  }
  size_t projections = truth.projection_marker.size();
  if (!truth.projection_offsets.empty()) {
    MC_RETURN_IF_PROBLEM(CheckOffsets("/truth/projection_offsets", truth.projection_offsets,
                                      camera_frames, projections, "/truth/projection_marker"));
  } else if (projections > 0) {
    return Problem{"/truth/projection_offsets", "is missing, but there are projections"};
  }
  MC_RETURN_IF_PROBLEM(CheckCount("/truth/projection_x", truth.projection_x.size(), projections,
                                  "/truth/projection_marker"));
  MC_RETURN_IF_PROBLEM(CheckCount("/truth/projection_y", truth.projection_y.size(), projections,
                                  "/truth/projection_marker"));
  MC_RETURN_IF_PROBLEM(CheckCount("/truth/projection_visible", truth.projection_visible.size(),
                                  projections, "/truth/projection_marker"));
  MC_RETURN_IF_PROBLEM(CheckRange("/truth/projection_marker", truth.projection_marker, 0,
                                  static_cast<int64_t>(markers), "a marker index"));
  MC_RETURN_IF_PROBLEM(
      CheckRange("/truth/projection_visible", truth.projection_visible, 0, 2, "0 or 1"));
  if (!truth.centroid_marker.empty()) {
    if (!context.num_centroids) {
      return Problem{"/truth/centroid_marker", "is present, but the file has no centroids"};
    }
    MC_RETURN_IF_PROBLEM(CheckCount("/truth/centroid_marker", truth.centroid_marker.size(),
                                    *context.num_centroids, "one per centroid in /centroids"));
    MC_RETURN_IF_PROBLEM(CheckRange("/truth/centroid_marker", truth.centroid_marker, kTruthMerged,
                                    static_cast<int64_t>(markers),
                                    "a marker index, -1 ghost or -2 merged"));
  }
  if (!truth.point_marker.empty()) {
    if (!context.num_points) {
      return Problem{"/truth/point_marker", "is present, but the file has no points"};
    }
    MC_RETURN_IF_PROBLEM(CheckCount("/truth/point_marker", truth.point_marker.size(),
                                    *context.num_points, "one per point in /points"));
    MC_RETURN_IF_PROBLEM(CheckRange("/truth/point_marker", truth.point_marker, kTruthGhost,
                                    static_cast<int64_t>(markers), "a marker index or -1 ghost"));
  }
  return std::nullopt;
}

TruthContext ContextOf(const h5::File& file) {
  TruthContext context;
  if (file.IsDataset("/frame_index")) {
    h5::Dims dims = file.OpenDataset("/frame_index").dims();
    if (dims.size() == 1) context.num_frames = static_cast<int64_t>(dims[0]);
  }
  if (file.IsDataset("/centroids/x")) {
    h5::Dims dims = file.OpenDataset("/centroids/x").dims();
    if (dims.size() == 1) context.num_centroids = dims[0];
  }
  if (file.IsDataset("/points/position")) {
    h5::Dims dims = file.OpenDataset("/points/position").dims();
    if (!dims.empty()) context.num_points = dims[0];
  }
  return context;
}

template <typename T>
void ReadIfPresent(const h5::File& file, const std::string& path, std::vector<int64_t> shape,
                   std::vector<T>* values) {
  if (file.Exists(path)) *values = file.ReadDataset<T>(path, shape);
}

}  // namespace

namespace stage_internal {

void WriteTruth(h5::File& file, const TruthData& truth, const TruthContext& context) {
  CheckForWrite(FindTruthProblem(truth, context), "WriteTruth");
  hsize_t frames = static_cast<hsize_t>(truth.num_frames);
  hsize_t markers = truth.marker_names.size();
  file.CreateGroup("/truth");
  file.WriteNumberAttribute<int64_t>("/truth", "num_frames", truth.num_frames);
  if (!truth.marker_names.empty()) file.WriteStringList("/truth/marker_names", truth.marker_names);
  if (!truth.marker_position.empty()) {
    WriteArray<double>(file, "/truth/marker_position", truth.marker_position, {frames, markers, 3});
  }
  if (!truth.coordinate_names.empty()) {
    file.WriteStringList("/truth/coordinate_names", truth.coordinate_names);
  }
  if (!truth.q.empty()) {
    WriteArray<double>(file, "/truth/q", truth.q, {frames, truth.coordinate_names.size()});
  }
  if (!truth.camera_ids.empty()) file.WriteStringList("/truth/camera_ids", truth.camera_ids);
  if (!truth.projection_offsets.empty()) {
    hsize_t count = truth.projection_marker.size();
    WriteArray<int64_t>(file, "/truth/projection_offsets", truth.projection_offsets,
                        {truth.projection_offsets.size()});
    WriteArray<int32_t>(file, "/truth/projection_marker", truth.projection_marker, {count});
    WriteArray<float>(file, "/truth/projection_x", truth.projection_x, {count});
    WriteArray<float>(file, "/truth/projection_y", truth.projection_y, {count});
    WriteArray<uint8_t>(file, "/truth/projection_visible", truth.projection_visible, {count});
  }
  if (!truth.centroid_marker.empty()) {
    WriteArray<int32_t>(file, "/truth/centroid_marker", truth.centroid_marker,
                        {truth.centroid_marker.size()});
  }
  if (!truth.point_marker.empty()) {
    WriteArray<int32_t>(file, "/truth/point_marker", truth.point_marker,
                        {truth.point_marker.size()});
  }
}

}  // namespace stage_internal

std::optional<TruthData> ReadTruth(const h5::File& file) {
  ReadFileKind(file);
  if (!file.IsGroup("/truth")) return std::nullopt;
  TruthData truth;
  int64_t frames = file.ReadNumberAttribute<int64_t>("/truth", "num_frames");
  if (frames < 0 || frames > std::numeric_limits<int>::max()) {
    throw InputError(file.name(), "attribute 'num_frames' of /truth",
                     "is " + std::to_string(frames) + ", not a frame count");
  }
  truth.num_frames = static_cast<int>(frames);
  if (file.Exists("/truth/marker_names")) {
    truth.marker_names = file.ReadStringList("/truth/marker_names");
  }
  if (file.Exists("/truth/coordinate_names")) {
    truth.coordinate_names = file.ReadStringList("/truth/coordinate_names");
  }
  if (file.Exists("/truth/camera_ids")) truth.camera_ids = file.ReadStringList("/truth/camera_ids");
  int64_t markers = truth.num_markers();
  ReadIfPresent(file, "/truth/marker_position", {frames, markers, 3}, &truth.marker_position);
  ReadIfPresent(file, "/truth/q", {frames, truth.num_coordinates()}, &truth.q);
  ReadIfPresent(file, "/truth/projection_offsets", {frames * truth.num_cameras() + 1},
                &truth.projection_offsets);
  ReadIfPresent(file, "/truth/projection_marker", {h5::kAnyDim}, &truth.projection_marker);
  int64_t projections = static_cast<int64_t>(truth.projection_marker.size());
  ReadIfPresent(file, "/truth/projection_x", {projections}, &truth.projection_x);
  ReadIfPresent(file, "/truth/projection_y", {projections}, &truth.projection_y);
  ReadIfPresent(file, "/truth/projection_visible", {projections}, &truth.projection_visible);
  ReadIfPresent(file, "/truth/centroid_marker", {h5::kAnyDim}, &truth.centroid_marker);
  ReadIfPresent(file, "/truth/point_marker", {h5::kAnyDim}, &truth.point_marker);
  stage_internal::ThrowIfProblem(file, FindTruthProblem(truth, ContextOf(file)));
  return truth;
}

std::optional<TruthData> ReadTruth(const std::string& path) {
  return ReadTruth(h5::File::Open(path));
}

void CopyWithoutTruth(const std::string& in, const std::string& out) {
  h5::File source = h5::File::Open(in);
  ReadFileKind(source);
  stage_internal::WriteAtomically(out, [&](h5::File& target) {
    source.CopyAttributes("/", target, "/");
    for (const std::string& name : source.ListGroup("/")) {
      if (name == "truth") continue;
      source.CopyObject("/" + name, target, "/" + name);
    }
  });
}

}  // namespace mc
