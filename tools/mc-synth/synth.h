#pragma once

#include <cstdint>
#include <string>

#include "formats/stage/frames_file.h"
#include "tools/mc-synth/motion.h"
#include "tools/mc-synth/placement.h"
#include "tools/mc-synth/render.h"
#include "tools/mc-synth/studio.h"

namespace mc {

struct SynthOptions {
  // Subject: a model YAML, or a BVH file whose skeleton becomes the model and
  // whose motion drives it. A bare name ("human41") means models/<name>.yaml.
  std::string model = "human41";
  std::string markers;  // optional marker set YAML replacing the model's markers
  // A wand YAML (formats/calibration/wand_file.h): when given, the subject is
  // that wand, waved through the volume for duration_s (a calibration trial);
  // model, markers and motion are then ignored.
  std::string wand;
  // A floor frame YAML (formats/calibration/floor_file.h): when given (and no
  // wand), the subject is its markers lying still for duration_s (a floor
  // trial for mc-calibrate cameras --floor).
  std::string static_markers;
  double bvh_meters_per_unit = 0.056;  // CMU's cgspeed BVH units
  // Where a BVH clip's motion is put in the volume (placement.h).
  Placement placement = Placement::kFit;
  // Recorded motion for a YAML model: a BVH file whose poses are retargeted
  // onto the model by the mc.retarget map `retarget` (tools/mc-synth/retarget.h,
  // models/cmu_bvh_to_human41.retarget.yaml). Both or neither.
  std::string motion_bvh;
  std::string retarget;
  // Motion for YAML models (BVH files bring their own).
  MotionKind motion = MotionKind::kMix;
  double duration_s = 10.0;  // procedural length; for BVH: at most this long (0: all)
  // Cameras: a calibration YAML or a rig name ("studio10" = models/studio10.yaml).
  std::string rig = "studio10";
  double frame_rate_hz = 0;  // 0: the rig's frame_rate_hz
  StudioOptions studio;
  RenderOptions render;
  // Outputs: any subset; each a stage file per formats/SPEC.md with /truth.
  std::string frames_path, centroids_path, points_path, labels_path, pose_path;
  // How the frames file stores its images (formats/SPEC.md, "Choosing a
  // layout"): LZ4 by default, 20-50x cheaper to write than deflate and ~3x
  // cheaper to read (other HDF5 readers need hdf5-filter-plugin); deflate
  // for readers without the plugin. Encoded in the rendering workers.
  FrameCompression frames_compression = FrameCompression::kLz4;
  int deflate_level = 1;  // 1-9, with kDeflate
  int threads = 1;
  std::string command_line;  // provenance

  // Throws OptionsError naming the flag and the rule it breaks.
  void Validate() const;
};

struct SynthSummary {
  int num_frames = 0;
  int num_cameras = 0;
  int num_markers = 0;
  int num_dof = 0;
  int64_t projections_visible = 0;  // marker-camera-frames
  int64_t projections_total = 0;
  int64_t blobs = 0;
  int64_t ghost_blobs = 0;
  int64_t merged_blobs = 0;
  int64_t missing_camera_frames = 0;
  int64_t points = 0;
  int64_t ghost_points = 0;
  int64_t labeled_marker_frames = 0;
  bool placement_checked = false;  // a subject's motion (not a wand or floor trial)
  PlacementSummary placement;
  double seconds = 0;
  std::string Report() const;  // a short human summary for stderr
};

// Synthesizes a trial and writes the requested stage files.
SynthSummary RunSynth(const SynthOptions& options);

// An existing path is returned as is; else "human41" or "human41.markers20"
// resolves to models/<name>.yaml when that exists.
std::string ResolveModelsPath(const std::string& name_or_path);

}  // namespace mc
