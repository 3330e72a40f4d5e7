#pragma once

// mc-import: marker data of other systems into this toolchain's stage files.
//
//   C3D / TRC -> labels file (*.labels.h5): one marker per labeled point,
//     positions in metres (POINT:UNITS / Units converted) in the toolchain's
//     Z-up world (TRC files are taken as Y-up, see file_up), missing samples NaN
//     whatever the writer used (negative C3D residual, blanks, NaN, 0,0,0).
//     C3D points that are not markers (angles, forces, moments, powers,
//     scalars, virtual points such as joint centres and segment axes) are left
//     out unless keep_non_markers; unlabeled points (C3D labels "*N", TRC
//     values beyond the named markers) go to the unlabeled points.
//   C3D / TRC with as_points -> points file (*.m3d.h5): every present point
//     of each frame (markers and unlabeled), labels dropped, optionally in a
//     shuffled order per frame; /truth keeps the original labels
//     (marker_names, marker_position, point_marker), so that a labeler's
//     output can be scored with mc-eval against them.
//   BVH -> pose file (*.pose.h5) with the BVH skeleton as the model (/model).

#include <cstdint>
#include <string>
#include <vector>

namespace mc {

struct ImportOptions {
  std::string input_path;   // *.c3d, *.trc or *.bvh (by extension, any case)
  std::string output_path;  // the stage file to write
  bool as_points = false;   // C3D/TRC: write a points file instead of labels
  bool shuffle = false;     // as_points: shuffle the points of every frame
  uint64_t seed = 1;        // the seed of the shuffle, the drops and the ghosts
  // as_points: damage the trial like a worse capture would, to test a labeler
  // on real motion. Each present point is dropped with this probability (a
  // dropped marker's /truth position is NaN, like the file's own gaps, so
  // mc-eval does not count it as a visible marker-frame).
  double drop_fraction = 0;
  // as_points: ghost points added per frame, as a fraction of the frame's
  // points (after the drops; the fractional part rounded at random), placed
  // uniformly in the bounding box of the frame's points grown by
  // ghost_margin_m on every side; /truth point_marker -1.
  double ghost_fraction = 0;
  double ghost_margin_m = 0.3;
  bool keep_non_markers = false;  // C3D: keep angles, forces, virtual points as markers
  bool zero_is_missing = true;    // a point at exactly 0,0,0 is missing
  // C3D: a file that ends inside its point data gives its complete frames
  // (with a warning saying how many are missing) instead of an error.
  bool allow_truncated = false;
  // The up axis of the input file's frame: "y" or "z"; empty: the format's
  // convention, y for TRC (OpenSim, and mc-export writes TRC Y-up), z for C3D.
  // A Y-up file is turned into the toolchain's Z-up world by
  // world_from_file = Rx(+90 deg): file +Y -> world +Z, file +Z -> world -Y
  // (the inverse of mc-export's conversion).
  std::string file_up;
  // Remove a "Subject:" prefix from marker names (Vicon writes "Male:LFWT").
  bool strip_subject_prefix = false;
  double bvh_meters_per_unit = 0.01;  // BVH length unit (CMU's cgspeed files: 0.056444)
  std::string bvh_world_up = "z";     // "z" or "y"
  std::string command_line;           // provenance

  // Throws OptionsError naming the flag and the rule it breaks.
  void Validate() const;
};

struct ImportSummary {
  std::string input_format;  // "c3d", "trc" or "bvh"
  std::string output_kind;   // "labels", "points" or "pose"
  int num_frames = 0;
  int num_markers = 0;          // labels: markers written; points: labeled points in /truth
  int64_t num_points = 0;       // points: points written; labels: unlabeled points
  int64_t dropped_points = 0;   // points: present points left out (drop_fraction)
  int64_t ghost_points = 0;     // points: ghosts added (ghost_fraction)
  int64_t missing_samples = 0;  // labels: marker-frames without a position
  int num_coordinates = 0;      // pose
  double frame_rate_hz = 0;
  std::vector<std::string> left_out;  // C3D points left out, "LHipAngles (angle)"
  std::vector<std::string> warnings;  // the readers' warnings and renamed duplicates
  std::string Report() const;         // a few human lines for stderr
};

ImportSummary RunImport(const ImportOptions& options);

}  // namespace mc
