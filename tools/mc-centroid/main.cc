// mc-centroid: finds the marker blobs in every camera's images (a frames file,
// or image sequences) and writes their sub-pixel centroids (a centroids file).

#include <string>
#include <vector>

#include "core/util/allocator.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/tool_main.h"
#include "tools/mc-centroid/centroid.h"

namespace {

// "cam01=30" -> ("cam01", 30); "30" -> ("", 30).
std::pair<std::string, int> ParseThreshold(const std::string& text) {
  const size_t eq = text.rfind('=');
  const std::string id = eq == std::string::npos ? "" : text.substr(0, eq);
  const std::string number = eq == std::string::npos ? text : text.substr(eq + 1);
  size_t used = 0;
  long value = -1;
  try {
    value = std::stol(number, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != number.size() || value < 0 || value > 65535 ||
      (eq != std::string::npos && id.empty())) {
    throw mc::UsageError("--threshold takes N or CAMERA=N (0 <= N <= 65535 DN), not '" + text +
                         "'");
  }
  return {id, static_cast<int>(value)};
}

}  // namespace

// Old spellings (README "Flags"): still accepted, with a warning.
constexpr mc::FlagAlias kOldSpellings[] = {
    {"--rate", "--rate-hz"},         {"--min-area", "--min-area-px"},
    {"--max-area", "--max-area-px"}, {"--mask-margin", "--mask-margin-px"},
    {"--write-mask", "--mask-out"},
};

int main(int argc, char** argv) {
  mc::KeepFreedMemoryForReuse();  // a short run over one file (allocator.h)
  mc::CentroidOptions options;
  mc::CommonOptions common;
  CLI::App app(
      "Finds the marker blobs in every camera's images and writes their sub-pixel centroids.\n"
      "Examples:\n"
      "  mc-centroid trial.frames.h5 -o trial.c2d.h5\n"
      "  mc-centroid --images 'cam01=shots/cam01' --images 'cam02=shots/cam02/*.png' \\\n"
      "              --rate-hz 30 -o trial.c2d.h5",
      "mc-centroid");
  mc::AddCommonOptions(app, &common);
  std::vector<std::string> images, thresholds;
  bool auto_threshold = false, no_split = false, no_fit = false;
  app.add_option("input", options.input_path, "The frames file (*.frames.h5)");
  app.add_option("-o,--output", options.output_path, "The centroids file to write (*.c2d.h5)")
      ->required();
  // Repeatable options take one value per occurrence (so that they never
  // swallow the positional input).
  app.add_option("--images", images,
                 "Instead of a frames file: CAMERA=DIR_OR_GLOB, one per camera (PGM, PNG, TIFF)")
      ->allow_extra_args(false);
  app.add_option("--rate-hz", options.images.frame_rate_hz, "Frame rate of --images (Hz)");
  app.add_option("--bit-depth", options.images.bit_depth,
                 "Significant bits of 16-bit --images files, 9-16 (default 16; 8-bit files: 8)");
  app.add_option("--calibration", options.images.calibration_path,
                 "Calibration YAML to carry into the output (--images input)");
  app.add_option("--threshold", thresholds,
                 "Fixed threshold in DN, for all cameras (N) or one (CAMERA=N); pixels above it "
                 "are blob pixels")
      ->allow_extra_args(false);
  app.add_flag("--auto-threshold", auto_threshold,
               "Threshold each camera above its background (the default)");
  app.add_option("--threshold-sigmas", options.threshold_sigmas,
                 "Auto threshold: noise SDs above the background")
      ->capture_default_str();
  app.add_option("--min-contrast", options.min_contrast_dn,
                 "Auto threshold: at least this far above the background (DN at 8 bits)")
      ->capture_default_str();
  app.add_option("--background-frames", options.background_frames,
                 "Frames per camera to estimate the background from")
      ->capture_default_str();
  auto& detector = options.detector;
  app.add_option("--min-area-px", detector.min_area, "Smallest blob (px)")->capture_default_str();
  app.add_option("--max-area-px", detector.max_area, "Largest blob (px)")->capture_default_str();
  app.add_option("--min-roundness", detector.min_roundness,
                 "Drop blobs less round than this (0..1)")
      ->capture_default_str();
  app.add_option("--refine-roundness", detector.refine_roundness,
                 "Examine blobs less round than this for merged markers and cuts")
      ->capture_default_str();
  app.add_flag("--no-split", no_split, "Never split merged markers");
  app.add_flag("--no-fit", no_fit,
               "No refit (profile or circle) of blobs cut by the border, a mask or an occluder");
  app.add_option("--mask", options.mask_path, "Mask file (mc.masks YAML: rectangles, images)");
  app.add_option("--learn-mask", options.learn_mask_paths,
                 "Learn masks from an empty-volume frames file (repeatable)")
      ->allow_extra_args(false);
  app.add_option("--learn-mask-fraction", options.learn_mask_fraction,
                 "Learned masks: fraction of the empty frames a pixel must be bright in (0: any)")
      ->capture_default_str();
  app.add_option("--mask-margin-px", options.mask_margin_px, "Learned masks grow by this much (px)")
      ->capture_default_str();
  app.add_option("--mask-out", options.write_mask_path,
                 "Write the masks in use to this mc.masks YAML file");

  return mc::RunTool(app, argc, argv, &common, kOldSpellings, [&] {
    for (const std::string& spec : images) {
      const size_t eq = spec.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
        throw mc::UsageError("--images takes CAMERA=DIR_OR_GLOB, not '" + spec + "'");
      }
      options.images.cameras.push_back({spec.substr(0, eq), spec.substr(eq + 1)});
    }
    bool global = false;
    for (const std::string& text : thresholds) {
      auto [id, value] = ParseThreshold(text);
      if (id.empty()) {
        if (global) throw mc::UsageError("--threshold N given twice");
        global = true;
        options.threshold = value;
      } else {
        options.camera_thresholds.emplace_back(id, value);
      }
    }
    if (global && auto_threshold) {
      throw mc::UsageError("--threshold N and --auto-threshold exclude each other");
    }
    options.auto_threshold = !global;
    detector.split_merged = !no_split;
    detector.fit_partial = !no_fit;
    options.threads = common.threads;
    options.command_line = mc::CommandLineString(argc, argv);
    const mc::CentroidSummary summary = mc::RunCentroid(options);
    MC_LOG(kInfo) << summary.Report();
  });
}
