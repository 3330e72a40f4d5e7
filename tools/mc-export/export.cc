#include "tools/mc-export/export.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <vector>

#include "core/geometry/rotation.h"
#include "core/util/atomic_file.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "core/util/std_streams.h"
#include "formats/c3d/c3d.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/frames_file.h"
#include "formats/subject/model_file.h"
#include "tools/mc-export/bvh_writer.h"
#include "tools/mc-export/opensim_export.h"
#include "tools/mc-export/tables.h"

namespace mc {
namespace {

// The end of --frames' "A:B" at `text`; empty gives `fallback`.
bool ParseFrameBound(const std::string& text, int64_t fallback, int64_t* value) {
  if (text.empty()) {
    *value = fallback;
    return true;
  }
  size_t used = 0;
  try {
    *value = std::stoll(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == text.size() && *value >= 0;
}

struct FrameRange {
  int64_t begin = 0, end = 0;
};

FrameRange ResolveFrames(const ExportOptions& options, int64_t frames) {
  FrameRange range{0, frames};
  if (options.frames.empty()) return range;
  const size_t colon = options.frames.find(':');
  ParseFrameBound(options.frames.substr(0, colon), 0, &range.begin);
  ParseFrameBound(options.frames.substr(colon + 1), frames, &range.end);
  if (range.end > frames || range.begin >= range.end) {
    throw InputError(options.input_path, "--frames " + options.frames,
                     "the file has " + std::to_string(frames) + " frames (rows 0 to " +
                         std::to_string(frames - 1) + "), so " + options.frames +
                         " selects none or runs past its end",
                     "give A:B with 0 <= A < B <= " + std::to_string(frames));
  }
  return range;
}

double UnitsPerMeter(const std::string& units) {
  if (units == "m") return 1.0;
  if (units == "cm") return 100.0;
  return 1000.0;  // "mm" (Validate allows nothing else)
}

const char* KindFormat(FileKind kind) { return FileKindFormat(kind); }

[[noreturn]] void WrongKind(const ExportOptions& options, FileKind kind, const char* needed) {
  throw InputError(options.input_path, "root attribute 'format'",
                   std::string("is a ") + KindFormat(kind) + " file, but " + needed,
                   "export BVH from a *.pose.h5 (mc-solve), TRC or C3D from a *.labels.h5 "
                   "(mc-label), or any stage file to CSV");
}

int64_t CountGaps(const std::vector<int64_t>& frame_index, FrameRange range) {
  int64_t gaps = 0;
  for (int64_t t = range.begin + 1; t < range.end; ++t) {
    if (frame_index[t] != frame_index[t - 1] + 1) ++gaps;
  }
  return gaps;
}

void WriteText(const std::string& path, const std::string& text) {
  AtomicOutputFile output(path);
  {
    std::ofstream stream(output.temp_path(), std::ios::binary | std::ios::trunc);
    stream.write(text.data(), static_cast<std::streamsize>(text.size()));
    stream.flush();
    if (!stream) {
      throw InputError(path, "writing", "could not write the file",
                       "check that the directory exists, is writable and has space");
    }
  }
  output.Commit();
}

// Pose rows [begin, end) as a matrix, with unusable frames (any NaN) held at
// the nearest earlier usable one (or the first usable one).
Eigen::MatrixXd UsablePoses(const PoseData& pose, FrameRange range, const std::string& path,
                            int64_t* held) {
  const int dof = pose.num_coordinates();
  Eigen::MatrixXd q(range.end - range.begin, dof);
  std::vector<char> usable(q.rows());
  int64_t first_usable = -1;
  for (int64_t r = 0; r < q.rows(); ++r) {
    const std::span<const double> row = pose.Q(range.begin + r);
    usable[r] = 1;
    for (int i = 0; i < dof; ++i) {
      q(r, i) = row[i];
      if (!std::isfinite(row[i])) usable[r] = 0;
    }
    if (usable[r] && first_usable < 0) first_usable = r;
  }
  if (first_usable < 0) {
    throw InputError(path, "/pose/q", "no exported frame has a usable pose (all are NaN)",
                     "choose other --frames, or solve the trial again");
  }
  *held = 0;
  int64_t last = first_usable;
  for (int64_t r = 0; r < q.rows(); ++r) {
    if (usable[r]) {
      last = r;
    } else {
      q.row(r) = q.row(last);
      ++*held;
    }
  }
  return q;
}

}  // namespace

ExportFormat TargetFormat(const ExportOptions& options) {
  if (options.format.empty()) return FormatFromPath(options.output_path);
  if (options.format == "bvh") return ExportFormat::kBvh;
  if (options.format == "trc") return ExportFormat::kTrc;
  if (options.format == "c3d") return ExportFormat::kC3d;
  if (options.format == "csv") return ExportFormat::kCsv;
  if (options.format == "mot") return ExportFormat::kMot;
  if (options.format == "osim-markers") return ExportFormat::kOsimMarkerSet;
  throw UsageError("--format must be bvh, trc, c3d, csv, mot or osim-markers, not '" +
                   options.format + "'");
}

const char* ToString(ExportFormat format) {
  switch (format) {
    case ExportFormat::kBvh:
      return "bvh";
    case ExportFormat::kTrc:
      return "trc";
    case ExportFormat::kC3d:
      return "c3d";
    case ExportFormat::kCsv:
      return "csv";
    case ExportFormat::kMot:
      return "mot";
    case ExportFormat::kOsimMarkerSet:
      return "osim-markers";
  }
  return "?";
}

ExportFormat FormatFromPath(const std::string& path) {
  if (IsStdStreamPath(path)) {
    throw UsageError(
        "-o - (stdout) has no extension to tell the format: give --to bvh|trc|c3d|csv");
  }
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == ".bvh") return ExportFormat::kBvh;
  if (extension == ".trc") return ExportFormat::kTrc;
  if (extension == ".c3d") return ExportFormat::kC3d;
  if (extension == ".csv") return ExportFormat::kCsv;
  if (extension == ".mot") return ExportFormat::kMot;
  if (extension == ".xml") return ExportFormat::kOsimMarkerSet;
  throw UsageError("cannot tell the format from '" + path +
                   "': name the output *.bvh, *.trc *.c3d or *.csv, or give --format");
}

void ExportOptions::Validate() const {
  if (input_path.empty()) throw OptionsError("give the stage file to export (INPUT.h5)");
  if (output_path.empty()) {
    throw OptionsError("give the output file (-o OUTPUT.bvh|.trc|.c3d|.csv)");
  }
  const ExportFormat target = TargetFormat(*this);
  if (!frames.empty()) {
    const size_t colon = frames.find(':');
    int64_t a = 0, b = 0;
    if (colon == std::string::npos || !ParseFrameBound(frames.substr(0, colon), 0, &a) ||
        !ParseFrameBound(frames.substr(colon + 1), 1, &b) ||
        (colon + 1 < frames.size() && b <= a)) {
      throw OptionsError(
          "--frames must be A:B with whole numbers 0 <= A < B (rows A to B-1; "
          "either may be left out), not '" +
          frames + "'");
    }
  }
  if (rotation_only && target != ExportFormat::kBvh) {
    throw OptionsError("--rotation-only is for BVH output");
  }
  EulerOrder order;
  if (!ParseEulerOrder(rotation_order, &order)) {
    throw OptionsError("--rotation-order must be one of XYZ, XZY, YXZ, YZX, ZXY, ZYX, not '" +
                       rotation_order + "'");
  }
  if (!units.empty() && units != "m" && units != "cm" && units != "mm") {
    throw OptionsError("--length-unit must be m, cm or mm, not '" + units + "'");
  }
  if (up != "y" && up != "z") throw OptionsError("--up must be y or z, not '" + up + "'");
  if (target == ExportFormat::kCsv && !units.empty() && units != "m") {
    throw OptionsError("CSV is written in SI units (m): --length-unit " + units +
                       " does not apply");
  }
  if (target == ExportFormat::kCsv && up != "z") {
    throw OptionsError("CSV keeps the file's world frame: --up does not apply");
  }
  if (target == ExportFormat::kC3d && !units.empty() && units != "mm") {
    throw OptionsError("C3D is written in millimetres: --length-unit " + units + " does not apply");
  }
  if (target == ExportFormat::kC3d && up != "z") {
    throw OptionsError("C3D keeps the file's world frame (z up): --up does not apply");
  }
}

std::string ExportSummary::Report() const {
  std::string text = "wrote " + output_path + " (" + ToString(format) + ", " +
                     std::to_string(frames_written) + " of " + std::to_string(frames_in_file) +
                     " frames of a " + input_kind + " file, from row " +
                     std::to_string(first_frame) + ", " + std::to_string(columns) +
                     (format == ExportFormat::kBvh   ? " channels"
                      : format == ExportFormat::kTrc ? " markers"
                                                     : " columns") +
                     ")";
  if (frames_held > 0) {
    text += "; " + std::to_string(frames_held) + " frames without a usable pose hold the last one";
  }
  if (frame_gaps > 0) text += "; " + std::to_string(frame_gaps) + " gaps in the frame numbers";
  return text;
}

ExportSummary RunExport(const ExportOptions& options) {
  options.Validate();
  ExportSummary summary;
  summary.format = TargetFormat(options);
  summary.output_path = options.output_path;
  if (summary.format == ExportFormat::kMot || summary.format == ExportFormat::kOsimMarkerSet) {
    RunOpenSimExport(options, &summary);
    return summary;
  }
  // One open for the kind and the data: an HDF5 open costs ~1 ms here (its
  // metadata cache is allocated and zeroed each time).
  const h5::File input = h5::File::Open(options.input_path);
  const FileKind kind = ReadFileKind(input);
  summary.input_kind = KindFormat(kind);

  std::string text;
  const std::vector<int64_t>* frame_index = nullptr;
  FrameRange range;
  // Kept alive while `frame_index` points into them.
  PoseData pose;
  LabelsData labels;
  PointsData points;
  CentroidsData centroids;
  std::unique_ptr<FramesReader> frames;
  C3dWriteData c3d;

  if (summary.format == ExportFormat::kBvh) {
    if (kind != FileKind::kPose) WrongKind(options, kind, "BVH is made from a mc.pose file");
    pose = ReadPose(input);
    if (pose.trial.model_yaml.empty()) {
      throw InputError(options.input_path, "/model",
                       "the file carries no subject model, and BVH needs its tree",
                       "export a pose file written by mc-solve or mc-synth, which copy the model");
    }
    const Model model = ParseModelYaml(pose.trial.model_yaml, options.input_path + ":/model");
    if (model.num_dof() != pose.num_coordinates()) {
      throw InputError(options.input_path, "/pose/q",
                       "has " + std::to_string(pose.num_coordinates()) +
                           " coordinates but the model in /model has " +
                           std::to_string(model.num_dof()),
                       "the file is inconsistent: solve the trial again");
    }
    for (int i = 0; i < model.num_dof(); ++i) {
      if (model.dof(i).name != pose.coordinate_names[i]) {
        throw InputError(options.input_path, "/pose/coordinate_names[" + std::to_string(i) + "]",
                         "is '" + pose.coordinate_names[i] + "' but the model's coordinate " +
                             std::to_string(i) + " is '" + model.dof(i).name + "'",
                         "the file is inconsistent: solve the trial again");
      }
    }
    range = ResolveFrames(options, pose.num_frames);
    const Eigen::MatrixXd q = UsablePoses(pose, range, options.input_path, &summary.frames_held);
    BvhWriteOptions write;
    ParseEulerOrder(options.rotation_order, &write.rotation_order);
    write.units_per_meter = UnitsPerMeter(options.units.empty() ? "cm" : options.units);
    write.up_axis = options.up;
    write.rotation_only = options.rotation_only;
    const std::string dropped = options.rotation_only ? DroppedTranslations(model, q) : "";
    if (!dropped.empty()) {
      MC_LOG(kWarning) << options.input_path << ": " << dropped;
    }
    try {
      text = BvhText(model, q, 1.0 / pose.trial.frame_rate_hz, write);
    } catch (const std::invalid_argument& error) {
      throw InputError(options.input_path, "/model", error.what(),
                       "export this model's poses to CSV instead");
    }
    summary.columns = 6 + 3 * (model.num_links() - 1);
    for (int l = 1; l < model.num_links(); ++l)
      summary.columns += 3 * WritesPosition(model, l, write);
    frame_index = &pose.trial.frame_index;
  } else if (summary.format == ExportFormat::kTrc) {
    if (kind != FileKind::kLabels) WrongKind(options, kind, "TRC is made from a mc.labels file");
    labels = ReadLabels(input);
    range = ResolveFrames(options, labels.num_frames);
    const std::string units = options.units.empty() ? "mm" : options.units;
    text = LabelsTrc(labels, range.begin, range.end,
                     IsStdStreamPath(options.output_path)
                         ? std::string("stdout")
                         : std::filesystem::path(options.output_path).filename().string(),
                     BvhFromWorld(options.up), UnitsPerMeter(units), units);
    summary.columns = labels.num_markers();
    frame_index = &labels.trial.frame_index;
  } else if (summary.format == ExportFormat::kC3d) {
    if (kind != FileKind::kLabels) WrongKind(options, kind, "C3D is made from a mc.labels file");
    labels = ReadLabels(input);
    range = ResolveFrames(options, labels.num_frames);
    c3d.labels = labels.marker_names;
    c3d.num_frames = static_cast<int>(range.end - range.begin);
    c3d.frame_rate_hz = labels.trial.frame_rate_hz;
    c3d.first_frame = static_cast<int>(labels.trial.frame_index[range.begin] + 1);
    c3d.position_m.assign(labels.position.begin() + 3 * labels.Slot(range.begin, 0),
                          labels.position.begin() + 3 * labels.Slot(range.end, 0));
    summary.columns = labels.num_markers();
    frame_index = &labels.trial.frame_index;
  } else {
    switch (kind) {
      case FileKind::kPose:
        pose = ReadPose(input);
        range = ResolveFrames(options, pose.num_frames);
        text = PoseCsv(pose, range.begin, range.end);
        frame_index = &pose.trial.frame_index;
        break;
      case FileKind::kLabels:
        labels = ReadLabels(input);
        range = ResolveFrames(options, labels.num_frames);
        text = LabelsCsv(labels, range.begin, range.end);
        frame_index = &labels.trial.frame_index;
        break;
      case FileKind::kPoints:
        points = ReadPoints(input);
        range = ResolveFrames(options, points.num_frames());
        text = PointsCsv(points, range.begin, range.end);
        frame_index = &points.trial.frame_index;
        break;
      case FileKind::kCentroids:
        centroids = ReadCentroids(input);
        range = ResolveFrames(options, centroids.num_frames());
        text = CentroidsCsv(centroids, range.begin, range.end);
        frame_index = &centroids.trial.frame_index;
        break;
      case FileKind::kFrames:
        frames = std::make_unique<FramesReader>(FramesReader::Open(options.input_path));
        range = ResolveFrames(options, frames->num_frames());
        text = FramesCsv(*frames, range.begin, range.end);
        frame_index = &frames->trial().frame_index;
        break;
    }
    summary.columns = CsvFieldCount(text);
  }
  summary.frames_in_file = static_cast<int64_t>(frame_index->size());
  summary.first_frame = range.begin;
  summary.frames_written = range.end - range.begin;
  summary.frame_gaps = CountGaps(*frame_index, range);
  if (summary.format == ExportFormat::kC3d) {
    WriteC3dFile(options.output_path, c3d);
  } else {
    WriteText(options.output_path, text);
  }
  if (summary.frame_gaps > 0 && summary.format == ExportFormat::kBvh) {
    MC_LOG(kWarning) << options.input_path << ": " << summary.frame_gaps
                     << " gaps in frame_index (dropped frames): BVH frames are evenly spaced, "
                        "so the gaps are not kept in its timing";
  }
  if (summary.frames_held > 0) {
    MC_LOG(kWarning) << options.input_path << ": " << summary.frames_held
                     << " exported frames have no usable pose; they hold the last usable one";
  }
  return summary;
}

}  // namespace mc
