#pragma once

// mc-export: a stage file as BVH (pose files), TRC or C3D (labels files) or
// CSV (any stage file), for other programs (Blender, MotionBuilder, OpenSim,
// Vicon Nexus, Visual3D, Mokka, a spreadsheet).
//
// Conventions of the outputs:
// - BVH (tools/mc-export/bvh_writer.h): the model's tree, Y-up, default
//   centimetres, rotation order ZXY, Euler angles unwrapped, Frame Time
//   1 / frame_rate_hz.
// - TRC (OpenSim's marker file): tab-separated, Y-up, default millimetres;
//   a marker not seen in a frame has empty fields. Frame# is the recording's
//   frame number + 1 (1-based, as OpenSim counts), Time is frame number /
//   frame_rate_hz.
// - CSV: comma-separated, "\n", one header row of named columns, then one row
//   per frame; SI units and the file's own world frame (the unit is in each
//   column name); missing values (NaN) are empty fields; numbers in their
//   shortest exact form. The columns per kind are documented in tables.h.
// - C3D (formats/c3d's writer: Intel, float, POINT:UNITS mm): the labels'
//   markers in the file's own world frame (C3D users expect Z up, as the
//   toolchain's world is); the first frame is frame_index + 1; unseen
//   markers are missing (residual -1).
// The up conversion (--up z, the default: the world of the toolchain, z up)
// is bvh_from_world = Rx(-90 deg): world +Z -> +Y, world +Y -> -Z, +X -> +X.

#include <cstdint>
#include <string>

namespace mc {

// kMot, kOsimMarkerSet: OpenSim's motion and MarkerSet files (opensim_export.h).
enum class ExportFormat { kBvh, kTrc, kC3d, kCsv, kMot, kOsimMarkerSet };

struct ExportOptions {
  std::string input_path;   // a stage file (*.pose.h5, *.labels.h5, ...)
  std::string output_path;  // *.bvh, *.trc, *.c3d or *.csv
  // "bvh", "trc", "c3d", "csv", "mot", "osim-markers" (.xml); empty: from
  // output_path's extension.
  std::string format;
  // "A:B": the file's frames (rows, 0-based) A <= t < B; either end may be
  // left out ("10:", ":100"); empty: all frames.
  std::string frames;
  std::string rotation_order = "ZXY";  // BVH: XYZ, XZY, YXZ, YZX, ZXY or ZYX
  // "m", "cm" or "mm"; empty: the format's default (BVH cm, TRC mm). CSV is
  // always SI (m) and C3D mm; they refuse another unit.
  std::string units;
  // The up axis of the input's world: "z" (default, the toolchain's
  // convention) or "y". BVH and TRC are written Y-up; CSV and C3D keep the
  // world frame and refuse "y".
  std::string up = "z";
  // BVH: three rotation channels on every joint below the root (free and
  // slider joints there lose their translation, with a warning).
  bool rotation_only = false;

  // Throws OptionsError naming the flag and the rule it breaks.
  void Validate() const;
};

struct ExportSummary {
  ExportFormat format = ExportFormat::kCsv;
  std::string input_kind;  // "mc.pose", "mc.labels", ...
  std::string output_path;
  int64_t frames_in_file = 0;
  int64_t first_frame = 0;  // the exported rows [first_frame, first_frame + frames_written)
  int64_t frames_written = 0;
  int columns = 0;  // BVH: channels per frame; TRC, C3D: markers; CSV: columns
  // BVH: frames with no usable pose (NaN: the solver failed) written as the
  // nearest earlier usable pose (or the first usable one).
  int64_t frames_held = 0;
  // Gaps in frame_index (dropped frames) inside the exported range. BVH's
  // frames are evenly spaced, so a BVH with gaps plays them back shortened.
  int64_t frame_gaps = 0;

  std::string Report() const;  // one human line
};

// The format an output path's extension names; throws UsageError otherwise.
ExportFormat FormatFromPath(const std::string& path);
// The format --format names, else FormatFromPath(output_path); throws
// UsageError for anything else.
ExportFormat TargetFormat(const ExportOptions& options);
const char* ToString(ExportFormat format);

// Reads the input, converts and writes the output atomically. Throws
// InputError when the input kind does not fit the format (BVH needs a pose
// file with its model, TRC and C3D a labels file), for --frames outside the file,
// and for data the format cannot hold.
ExportSummary RunExport(const ExportOptions& options);

}  // namespace mc
