#include "tools/mc-import/import.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "core/kinematics/model.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "formats/c3d/c3d.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/stage_provenance.h"
#include "formats/subject/bvh.h"
#include "formats/subject/model_file.h"
#include "formats/trc/trc.h"
#include "tools/mc-import/osim_import.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// Marker trajectories in metres, whatever file they came from.
struct Trajectories {
  double frame_rate_hz = 0;
  std::vector<int64_t> frame_index;  // T
  std::vector<std::string> names;    // M
  std::vector<double> position_m;    // T*M*3, NaN when missing
  std::vector<int64_t> unlabeled_offsets = {0};
  std::vector<Eigen::Vector3d> unlabeled;
  std::vector<std::string> left_out;
  std::vector<std::string> warnings;
  int num_frames() const { return static_cast<int>(frame_index.size()); }
  int num_markers() const { return static_cast<int>(names.size()); }
};

// Unique, prefix-stripped names; a repeated name gets _2, _3, ...
void CleanNames(bool strip_prefix, Trajectories* data) {
  std::set<std::string> used;
  for (std::string& name : data->names) {
    if (strip_prefix) {
      const size_t colon = name.rfind(':');
      if (colon != std::string::npos && colon + 1 < name.size()) name = name.substr(colon + 1);
    }
    if (used.insert(name).second) continue;
    std::string renamed;
    for (int k = 2;; ++k) {
      renamed = name + "_" + std::to_string(k);
      if (used.insert(renamed).second) break;
    }
    data->warnings.push_back("marker name '" + name + "' is repeated; this one is named '" +
                             renamed + "'");
    name = renamed;
  }
}

Trajectories FromC3d(const ImportOptions& options) {
  C3dReadOptions read_options;
  read_options.zero_is_missing = options.zero_is_missing;
  read_options.allow_truncated = options.allow_truncated;
  const C3dFile c3d = ReadC3dFile(options.input_path, read_options);
  Trajectories out;
  out.warnings = c3d.warnings;
  out.frame_rate_hz = c3d.frame_rate_hz;
  for (int t = 0; t < c3d.num_frames; ++t) out.frame_index.push_back(int64_t{c3d.first_frame} + t);
  std::vector<int> kept, unlabeled;
  bool scaled_non_position = false;
  for (int i = 0; i < c3d.num_points; ++i) {
    const C3dPointKind kind = c3d.kinds[i];
    if (kind == C3dPointKind::kMarker ||
        (options.keep_non_markers && kind != C3dPointKind::kUnlabeled)) {
      kept.push_back(i);
      out.names.push_back(c3d.labels[i]);
      scaled_non_position |= kind != C3dPointKind::kMarker && kind != C3dPointKind::kVirtual;
    } else if (kind == C3dPointKind::kUnlabeled) {
      unlabeled.push_back(i);
    } else {
      out.left_out.push_back(c3d.labels[i] + " (" + ToString(kind) + ")");
    }
  }
  if (scaled_non_position) {
    out.warnings.push_back(
        "kept non-marker points (angles, forces, ...) are scaled like lengths (" + c3d.units +
        " to m); they are not positions");
  }
  const double m = c3d.meters_per_unit;
  out.position_m.reserve(static_cast<size_t>(c3d.num_frames) * kept.size() * 3);
  for (int t = 0; t < c3d.num_frames; ++t) {
    for (int i : kept) {
      for (int a = 0; a < 3; ++a) out.position_m.push_back(c3d.X(t, i, a) * m);
    }
    for (int i : unlabeled) {
      if (std::isnan(c3d.X(t, i, 0))) continue;
      out.unlabeled.emplace_back(c3d.X(t, i, 0) * m, c3d.X(t, i, 1) * m, c3d.X(t, i, 2) * m);
    }
    out.unlabeled_offsets.push_back(static_cast<int64_t>(out.unlabeled.size()));
  }
  return out;
}

Trajectories FromTrc(const ImportOptions& options) {
  TrcReadOptions read_options;
  read_options.zero_is_missing = options.zero_is_missing;
  const TrcFile trc = ReadTrcFile(options.input_path, read_options);
  Trajectories out;
  out.warnings = trc.warnings;
  out.frame_rate_hz = trc.data_rate_hz;
  out.frame_index = trc.frame_numbers;
  out.names = trc.marker_names;
  const double m = trc.meters_per_unit;
  out.position_m.reserve(trc.position.size());
  for (double v : trc.position) out.position_m.push_back(v * m);
  for (int t = 0; t < trc.num_frames(); ++t) {
    for (int64_t k = trc.unnamed_offsets[t]; k < trc.unnamed_offsets[t + 1]; ++k) {
      const double* p = &trc.unnamed_position[3 * k];
      out.unlabeled.emplace_back(p[0] * m, p[1] * m, p[2] * m);
    }
    out.unlabeled_offsets.push_back(static_cast<int64_t>(out.unlabeled.size()));
  }
  return out;
}

// world_from_file = Rx(+90 deg): (x, y, z) -> (x, -z, y).
void ToZUp(Trajectories* data) {
  auto rotate = [](double* p) {
    const double y = p[1];
    p[1] = -p[2];
    p[2] = y;
  };
  for (size_t k = 0; k + 2 < data->position_m.size(); k += 3) rotate(&data->position_m[k]);
  for (Eigen::Vector3d& p : data->unlabeled) rotate(p.data());
}

Provenance MakeProvenance(const ImportOptions& options) {
  return StageProvenance("mc-import", options.command_line, {options.input_path}, {});
}

void WriteLabels(const ImportOptions& options, const Trajectories& data, ImportSummary* summary) {
  LabelsData labels;
  labels.trial.frame_rate_hz = data.frame_rate_hz;
  labels.trial.frame_index = data.frame_index;
  labels.marker_names = data.names;
  labels.num_frames = data.num_frames();
  labels.position = data.position_m;
  const size_t slots = static_cast<size_t>(data.num_frames()) * data.num_markers();
  labels.confidence.resize(slots);
  labels.flags.resize(slots);
  labels.point_index.assign(slots, -1);
  for (size_t s = 0; s < slots; ++s) {
    const bool seen = !std::isnan(data.position_m[3 * s]);
    labels.confidence[s] = seen ? 1.0f : std::numeric_limits<float>::quiet_NaN();
    labels.flags[s] = seen ? kLabelMeasured : 0;
    summary->missing_samples += !seen;
  }
  labels.unlabeled_offsets = data.unlabeled_offsets;
  labels.unlabeled_position = data.unlabeled;
  WriteLabelsFile(options.output_path, labels, MakeProvenance(options));
  summary->output_kind = "labels";
  summary->num_points = static_cast<int64_t>(data.unlabeled.size());
}

// Uniform draws from a seeded generator, the same on every platform (the
// standard distributions' algorithms are not specified).
class PortableRandom {
 public:
  explicit PortableRandom(uint64_t seed) : rng_(seed) {}
  double Uniform() { return static_cast<double>(rng_() >> 11) * 0x1p-53; }  // [0, 1)
  uint64_t Below(uint64_t n) { return rng_() % n; }

 private:
  std::mt19937_64 rng_;
};

// Drops (drop_fraction) and ghosts (ghost_fraction, uniform in the bounding
// box of the frame's points grown by ghost_margin_m) of one frame, in place;
// a dropped marker's truth becomes NaN (not visible). Returns {dropped, ghosts}.
std::pair<int64_t, int64_t> DamageFrame(const ImportOptions& options, PortableRandom* random,
                                        std::vector<std::pair<Eigen::Vector3d, int32_t>>* frame,
                                        double* truth_frame) {
  int64_t dropped = 0;
  if (options.drop_fraction > 0) {
    size_t kept = 0;
    for (size_t i = 0; i < frame->size(); ++i) {
      if (random->Uniform() < options.drop_fraction) {
        const int32_t marker = (*frame)[i].second;
        if (marker >= 0) {
          for (int a = 0; a < 3; ++a) truth_frame[3 * marker + a] = kNaN;
        }
        ++dropped;
      } else {
        (*frame)[kept++] = (*frame)[i];
      }
    }
    frame->resize(kept);
  }
  if (!(options.ghost_fraction > 0) || frame->empty()) return {dropped, 0};
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d high = -low;
  for (const auto& [position, marker] : *frame) {
    low = low.cwiseMin(position);
    high = high.cwiseMax(position);
  }
  low.array() -= options.ghost_margin_m;
  high.array() += options.ghost_margin_m;
  const double expected = options.ghost_fraction * static_cast<double>(frame->size());
  const int64_t ghosts =
      static_cast<int64_t>(expected) + (random->Uniform() < expected - std::floor(expected));
  for (int64_t g = 0; g < ghosts; ++g) {
    Eigen::Vector3d position;
    for (int a = 0; a < 3; ++a) position[a] = low[a] + random->Uniform() * (high[a] - low[a]);
    frame->emplace_back(position, kTruthGhost);
  }
  return {dropped, ghosts};
}

void WritePoints(const ImportOptions& options, const Trajectories& data, ImportSummary* summary) {
  PointsData points;
  points.trial.frame_rate_hz = data.frame_rate_hz;
  points.trial.frame_index = data.frame_index;
  TruthData truth;
  truth.marker_names = data.names;
  truth.num_frames = data.num_frames();
  truth.marker_position = data.position_m;
  // Separate streams: the shuffle of a seed stays the same with or without damage.
  PortableRandom shuffle_random(options.seed);
  PortableRandom damage_random(options.seed ^ 0x9E3779B97F4A7C15ull);
  points.offsets.push_back(0);
  const int m = data.num_markers();
  std::vector<std::pair<Eigen::Vector3d, int32_t>> frame;
  for (int t = 0; t < data.num_frames(); ++t) {
    frame.clear();
    for (int k = 0; k < m; ++k) {
      const double* p = &data.position_m[(static_cast<size_t>(t) * m + k) * 3];
      if (!std::isnan(p[0])) frame.emplace_back(Eigen::Vector3d(p[0], p[1], p[2]), k);
    }
    for (int64_t u = data.unlabeled_offsets[t]; u < data.unlabeled_offsets[t + 1]; ++u) {
      frame.emplace_back(data.unlabeled[u], kTruthGhost);
    }
    const auto [dropped, ghosts] = DamageFrame(
        options, &damage_random, &frame, &truth.marker_position[static_cast<size_t>(t) * m * 3]);
    summary->dropped_points += dropped;
    summary->ghost_points += ghosts;
    if (options.shuffle) {  // Fisher-Yates with the seeded generator (same on every platform)
      for (size_t i = frame.size(); i > 1; --i) {
        std::swap(frame[i - 1], frame[shuffle_random.Below(i)]);
      }
    }
    for (const auto& [position, marker] : frame) {
      points.position.push_back(position);
      truth.point_marker.push_back(marker);
    }
    points.offsets.push_back(static_cast<int64_t>(points.position.size()));
  }
  const size_t n = points.position.size();
  points.residual_px.assign(n, std::numeric_limits<float>::quiet_NaN());
  points.ray_distance_m.assign(n, std::numeric_limits<float>::quiet_NaN());
  points.ray_offsets.assign(n + 1, 0);
  WritePointsFile(options.output_path, points, MakeProvenance(options), &truth);
  summary->output_kind = "points";
  summary->num_points = static_cast<int64_t>(n);
}

void ImportBvh(const ImportOptions& options, ImportSummary* summary) {
  const BvhFile bvh = ReadBvhFile(options.input_path);
  BvhImportOptions bvh_options;
  bvh_options.meters_per_unit = options.bvh_meters_per_unit;
  bvh_options.world_up = options.bvh_world_up;
  const Model model = ModelFromBvh(bvh, bvh_options);
  for (const std::string& note : BvhTranslationNotes(bvh)) {
    MC_LOG(kInfo) << options.input_path << ": " << note;
  }
  const Eigen::MatrixXd q = PoseFromBvhMotion(bvh, model, options.bvh_meters_per_unit);
  if (!(bvh.frame_time_s > 0) || !std::isfinite(bvh.frame_time_s)) {
    throw InputError(options.input_path, "Frame Time", "the frame time must be > 0",
                     "give the frame time in seconds");
  }
  PoseData pose;
  pose.trial.frame_rate_hz = 1.0 / bvh.frame_time_s;
  for (int t = 0; t < bvh.num_frames; ++t) pose.trial.frame_index.push_back(t);
  pose.trial.model_yaml = ModelToYaml(model);
  for (int d = 0; d < model.num_dof(); ++d) pose.coordinate_names.push_back(model.dof(d).name);
  pose.num_frames = bvh.num_frames;
  pose.q.resize(static_cast<size_t>(bvh.num_frames) * model.num_dof());
  for (int t = 0; t < bvh.num_frames; ++t) {
    for (int d = 0; d < model.num_dof(); ++d)
      pose.q[static_cast<size_t>(t) * model.num_dof() + d] = q(t, d);
  }
  // No markers were fitted: the residuals are unknown.
  pose.residual_rms_m.assign(bvh.num_frames, std::numeric_limits<float>::quiet_NaN());
  pose.residual_max_m.assign(bvh.num_frames, std::numeric_limits<float>::quiet_NaN());
  pose.status.assign(bvh.num_frames, 0);
  WritePoseFile(options.output_path, pose, MakeProvenance(options));
  summary->output_kind = "pose";
  summary->num_frames = bvh.num_frames;
  summary->num_coordinates = model.num_dof();
  summary->frame_rate_hz = pose.trial.frame_rate_hz;
}

}  // namespace

void ImportOptions::Validate() const {
  if (input_path.empty()) throw OptionsError("give the file to import (*.c3d, *.trc or *.bvh)");
  if (output_path.empty()) throw OptionsError("give the output file with -o");
  const std::string ext = Extension(input_path);
  if (ext != ".c3d" && ext != ".trc" && ext != ".bvh" && ext != ".osim") {
    throw OptionsError("the input '" + input_path +
                       "' must end in .c3d, .trc, .bvh or .osim (any case): mc-import reads those");
  }
  if (input_path == output_path) throw OptionsError("-o must not be the input file");
  if (as_points && ext == ".bvh") {
    throw OptionsError("--as-points takes a C3D or TRC file (a BVH file holds no points)");
  }
  if (shuffle && !as_points) throw OptionsError("--shuffle needs --as-points");
  if (!(drop_fraction >= 0 && drop_fraction < 1)) {
    throw OptionsError(
        "--drop-fraction must be in [0, 1) (the probability that a point is dropped)");
  }
  if (!(ghost_fraction >= 0 && ghost_fraction <= 10)) {
    throw OptionsError("--ghost-fraction must be in [0, 10] (ghosts per point of the frame)");
  }
  if (!(ghost_margin_m >= 0 && std::isfinite(ghost_margin_m))) {
    throw OptionsError("--ghost-margin-m must be a finite length >= 0 (metres)");
  }
  if ((drop_fraction > 0 || ghost_fraction > 0) && !as_points) {
    throw OptionsError("--drop-fraction and --ghost-fraction need --as-points");
  }
  if (!(std::isfinite(bvh_meters_per_unit) && bvh_meters_per_unit > 0)) {
    throw OptionsError("--bvh-unit-m must be a finite number > 0");
  }
  if (!file_up.empty() && file_up != "y" && file_up != "z") {
    throw OptionsError("--file-up must be y or z");
  }
  if (!file_up.empty() && ext == ".bvh") {
    throw OptionsError("--file-up is for C3D and TRC files (BVH: --bvh-world-up)");
  }
  if (allow_truncated && ext != ".c3d") throw OptionsError("--allow-truncated is for C3D files");
  if (bvh_world_up != "z" && bvh_world_up != "y") {
    throw OptionsError("--bvh-world-up must be z or y");
  }
}

std::string ImportSummary::Report() const {
  std::ostringstream out;
  if (output_kind == "model") {
    out << "mc-import: osim -> model file, " << num_coordinates << " coordinates, " << num_markers
        << " markers";
    return out.str();
  }
  out << "mc-import: " << input_format << " -> " << output_kind << " file, " << num_frames
      << " frames at " << frame_rate_hz << " Hz";
  if (output_kind == "labels") {
    out << ", " << num_markers << " markers (" << missing_samples << " marker-frames missing), "
        << num_points << " unlabeled points";
  } else if (output_kind == "points") {
    out << ", " << num_points << " points (" << num_markers << " labels kept in /truth)";
    if (dropped_points > 0 || ghost_points > 0) {
      out << "; " << dropped_points << " points dropped, " << ghost_points << " ghosts added";
    }
  } else {
    out << ", " << num_coordinates << " coordinates";
  }
  if (!left_out.empty()) {
    out << "\nleft out " << left_out.size()
        << " non-marker points (--keep-non-markers keeps them):";
    for (size_t i = 0; i < left_out.size() && i < 8; ++i) out << " " << left_out[i];
    if (left_out.size() > 8) out << " ...";
  }
  return out.str();
}

ImportSummary RunImport(const ImportOptions& options) {
  options.Validate();
  ImportSummary summary;
  const std::string ext = Extension(options.input_path);
  summary.input_format = ext.substr(1);
  if (ext == ".bvh") {
    ImportBvh(options, &summary);
    return summary;
  }
  if (ext == ".osim") {
    ImportOsim(options, &summary);
    return summary;
  }
  Trajectories data = ext == ".c3d" ? FromC3d(options) : FromTrc(options);
  const std::string up = !options.file_up.empty() ? options.file_up : ext == ".trc" ? "y" : "z";
  if (up == "y") ToZUp(&data);
  CleanNames(options.strip_subject_prefix, &data);
  if (data.num_markers() == 0 && data.unlabeled.empty()) {
    throw InputError(options.input_path, "", "the file holds no marker points",
                     data.left_out.empty() ? "give a file with marker trajectories"
                                           : "pass --keep-non-markers to import its other points");
  }
  for (const std::string& warning : data.warnings)
    MC_LOG(kWarning) << options.input_path << ": " << warning;
  if (options.as_points) {
    WritePoints(options, data, &summary);
  } else {
    WriteLabels(options, data, &summary);
  }
  summary.num_frames = data.num_frames();
  summary.num_markers = data.num_markers();
  summary.frame_rate_hz = data.frame_rate_hz;
  summary.left_out = data.left_out;
  summary.warnings = data.warnings;
  return summary;
}

}  // namespace mc
