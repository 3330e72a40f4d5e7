// mc-synth: the virtual studio. Synthesizes a capture of a subject model (or a
// BVH clip) in a camera rig and writes any stage file with its ground truth.
#include <iostream>

#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/tool_main.h"
#include "tools/mc-synth/synth.h"

// Old spellings (README "Flags"): still accepted, with a warning.
constexpr mc::FlagAlias kOldSpellings[] = {
    {"--bvh-unit", "--bvh-unit-m"},
    {"--duration", "--duration-s"},
    {"--rate", "--rate-hz"},
    {"--centroid-noise", "--centroid-noise-px"},
    {"--marker-size", "--marker-size-m"},
    {"--skin-slide", "--skin-slide-m"},
    {"--label-noise", "--label-noise-m"},
    {"--frames", "--frames-out"},
    {"--centroids", "--centroids-out"},
    {"--points", "--points-out"},
    {"--labels", "--labels-out"},
    {"--pose", "--pose-out"},
};

int main(int argc, char** argv) {
  mc::SynthOptions options;
  mc::CommonOptions common;
  CLI::App app(
      "Virtual studio: synthesizes a motion capture trial with ground truth in /truth.\n"
      "Example: mc-synth --model human41 --rig studio10 --duration-s 5 --centroids-out t.c2d.h5",
      "mc-synth");
  mc::AddCommonOptions(app, &common);
  std::string motion = "mix";
  app.add_option("--model", options.model,
                 "Subject model YAML, a BVH file (skeleton and motion), or a name in models/")
      ->capture_default_str();
  app.add_option("--markers", options.markers, "Marker set YAML replacing the model's markers");
  app.add_option("--wand", options.wand,
                 "Wand YAML: the subject is this wand waved through the volume "
                 "(a camera calibration trial; --model, --markers, --motion ignored)");
  app.add_option("--static-markers", options.static_markers,
                 "Floor frame YAML: the subject is its markers lying still (a floor trial for "
                 "mc-calibrate cameras --floor)");
  app.add_option("--bvh-unit-m", options.bvh_meters_per_unit, "Metres per BVH unit")
      ->capture_default_str();
  std::string placement = "fit";
  app.add_option("--placement", placement,
                 "Where a BVH clip goes in the volume: fit (its mean root at the centre if the "
                 "path fits, else its path's box centred), centre, mean, none (as recorded)")
      ->capture_default_str();
  app.add_option("--motion-bvh", options.motion_bvh,
                 "A BVH clip whose motion drives the --model YAML, mapped by --retarget");
  app.add_option("--retarget", options.retarget,
                 "mc.retarget YAML mapping the clip's links onto the model "
                 "(models/cmu_bvh_to_human41.retarget.yaml)");
  app.add_option("--motion", motion, "Procedural motion: walk, turn, arms, squat, mix")
      ->capture_default_str();
  app.add_option("--duration-s", options.duration_s,
                 "Seconds of motion (BVH: at most this much; 0 = whole clip)")
      ->capture_default_str();
  app.add_option("--rig", options.rig, "Camera calibration YAML or a rig name in models/")
      ->capture_default_str();
  app.add_option("--rate-hz", options.frame_rate_hz, "Frame rate in Hz (default: the rig's)");
  app.add_option("--seed", options.studio.seed, "Seed of every random choice")
      ->capture_default_str();
  auto& studio = options.studio;
  app.add_option("--centroid-noise-px", studio.centroid_noise_px, "2D centroid noise SD (px)")
      ->capture_default_str();
  app.add_option("--marker-size-m", studio.marker_diameter_m, "Marker diameter (m)")
      ->capture_default_str();
  app.add_flag("!--no-occlusion", studio.body_occlusion, "Markers are never hidden by the body");
  app.add_option("--dropout", studio.dropout_rate, "Chance a visible marker view is lost")
      ->capture_default_str();
  app.add_option("--ghosts", studio.ghost_rate, "Ghost blobs per camera-frame, fraction of markers")
      ->capture_default_str();
  app.add_option("--ghost-points", studio.ghost_point_rate,
                 "Ghost 3D points per frame, fraction of markers")
      ->capture_default_str();
  app.add_option("--merge-factor", studio.merge_factor,
                 "Blobs merge when closer than this times the sum of their radii")
      ->capture_default_str();
  app.add_option("--missing-camera-frames", studio.missing_camera_frame_rate,
                 "Chance a whole camera-frame is lost")
      ->capture_default_str();
  app.add_option("--skin-slide-m", studio.skin_slide_m, "SD of per-trial marker offset changes (m)")
      ->capture_default_str();
  app.add_option("--label-noise-m", studio.label_noise_m,
                 "SD of the noise on --labels-out positions (m)")
      ->capture_default_str();
  app.add_option("--min-cameras", studio.min_cameras, "Cameras a marker needs to become a point")
      ->capture_default_str();
  auto& render = options.render;
  app.add_option("--peak", render.peak_dn, "Blob peak intensity (DN); >= 255 saturates")
      ->capture_default_str();
  app.add_option("--image-noise", render.noise_dn, "Sensor noise SD (DN)")->capture_default_str();
  app.add_flag("--noise-everywhere", render.noise_everywhere,
               "Noise on every pixel (slow), not only around blobs");
  app.add_option("--bit-depth", render.bit_depth, "8 or 16")->capture_default_str();
  app.add_option("--frames-out", options.frames_path, "Write rendered images (frames file)");
  std::string frames_compression = "lz4";
  app.add_option("--frames-compression", frames_compression,
                 "Images in the frames file: lz4 (HDF5 LZ4 filter 32004; other readers need "
                 "hdf5-filter-plugin), deflate (any HDF5 reader; ~20x slower to write, ~3x to "
                 "read) or none")
      ->capture_default_str();
  app.add_option("--deflate-level", options.deflate_level, "1-9, with --frames-compression deflate")
      ->capture_default_str();
  app.add_option("--centroids-out", options.centroids_path, "Write 2D centroids (centroids file)");
  app.add_option("--points-out", options.points_path, "Write unlabeled 3D points (points file)");
  app.add_option("--labels-out", options.labels_path, "Write labeled markers (labels file)");
  app.add_option("--pose-out", options.pose_path, "Write the true pose (pose file)");

  return mc::RunTool(app, argc, argv, &common, kOldSpellings, [&] {
    if (!mc::ParseMotionKind(motion, &options.motion)) {
      throw mc::UsageError("--motion must be walk, turn, arms, squat or mix, not '" + motion + "'");
    }
    if (!mc::ParsePlacement(placement, &options.placement)) {
      throw mc::UsageError("--placement must be fit, centre, mean or none, not '" + placement +
                           "'");
    }
    if (frames_compression == "lz4") {
      options.frames_compression = mc::FrameCompression::kLz4;
    } else if (frames_compression == "deflate") {
      options.frames_compression = mc::FrameCompression::kDeflate;
    } else if (frames_compression == "none") {
      options.frames_compression = mc::FrameCompression::kNone;
    } else {
      throw mc::UsageError("--frames-compression must be lz4, deflate or none, not '" +
                           frames_compression + "'");
    }
    options.threads = common.threads;
    options.command_line = mc::CommandLineString(argc, argv);
    const mc::SynthSummary summary = mc::RunSynth(options);
    MC_LOG(kInfo) << summary.Report();
  });
}
