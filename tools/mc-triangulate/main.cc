// mc-triangulate: centroids file + calibration -> points file (unlabeled 3D
// points with the rays that made each).

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "core/util/allocator.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/tool_main.h"
#include "tools/mc-triangulate/triangulate.h"

namespace {

// "calibration", "none", or six numbers xmin,ymin,zmin,xmax,ymax,zmax.
void ParseVolume(const std::string& text, mc::TriangulateOptions* options) {
  if (text == "calibration") {
    options->volume_mode = mc::VolumeMode::kCalibration;
    return;
  }
  if (text == "none") {
    options->volume_mode = mc::VolumeMode::kNone;
    return;
  }
  std::vector<double> values;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    size_t used = 0;
    double value = std::nan("");
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || item.find_first_not_of(" \t", used) != std::string::npos) {
      throw mc::UsageError("--volume: '" + item +
                           "' is not a number (give 'calibration', "
                           "'none' or xmin,ymin,zmin,xmax,ymax,zmax in metres)");
    }
    values.push_back(value);
  }
  if (values.size() != 6) {
    throw mc::UsageError("--volume needs six numbers xmin,ymin,zmin,xmax,ymax,zmax (m), got " +
                         std::to_string(values.size()));
  }
  options->volume_mode = mc::VolumeMode::kGiven;
  options->volume_min = Eigen::Vector3d(values[0], values[1], values[2]);
  options->volume_max = Eigen::Vector3d(values[3], values[4], values[5]);
}

}  // namespace

// Old spellings (README "Flags"): still accepted, with a warning.
constexpr mc::FlagAlias kOldSpellings[] = {
    {"--calib", "--calibration"},
    {"--outlier-sigma", "--outlier-sigmas"},
};

int main(int argc, char** argv) {
  mc::KeepFreedMemoryForReuse();  // a short run over one file (allocator.h)
  mc::TriangulateOptions options;
  mc::CommonOptions common;
  CLI::App app(
      "Reconstructs the unlabeled 3D points of every frame from a centroids file: each centroid "
      "becomes a ray; pairs of rays of different cameras place virtual markers, which gather "
      "the rays passing near them; points are refined on their reprojection error, each "
      "centroid used at most once.\n"
      "Example: mc-triangulate trial.c2d.h5 -o trial.m3d.h5",
      "mc-triangulate");
  mc::AddCommonOptions(app, &common);
  std::string volume = "calibration";
  std::string search = "epipolar";
  app.add_option("input", options.input_path, "Centroids file (*.c2d.h5)")->required();
  app.add_option("-o,--output", options.output_path, "Points file to write (*.m3d.h5)")->required();
  app.add_option("--calibration", options.calibration_path,
                 "Calibration YAML (mc.calibration); default: the one the input carries");
  app.add_option("--min-cameras", options.min_cameras,
                 "Rays of different cameras a point needs (>= 2)")
      ->capture_default_str();
  app.add_option("--max-residual-px", options.max_residual_px,
                 "Largest reprojection error of any ray of a point (px); worse rays are dropped")
      ->capture_default_str();
  app.add_option("--max-residual-mm", options.max_residual_mm,
                 "Largest distance of any ray to its refined point (mm); 0: the ray tolerance")
      ->capture_default_str();
  app.add_option("--ray-tolerance-mm", options.ray_tolerance_mm,
                 "A ray joins a (virtual) marker when it passes this close (mm)")
      ->capture_default_str();
  app.add_option("--outlier-sigmas", options.outlier_sigma,
                 "Drop rays whose reprojection error exceeds this many times their camera's "
                 "noise, estimated from the trial (0: only --max-residual-px)")
      ->capture_default_str();
  app.add_option("--volume", volume,
                 "Capture volume: 'calibration' (its capture_volume, if any), 'none', or "
                 "xmin,ymin,zmin,xmax,ymax,zmax (m); points outside are dropped")
      ->capture_default_str();
  app.add_option("--search", search,
                 "Pair search: 'epipolar' (fast) or 'brute-force' (every pair; for comparisons)")
      ->capture_default_str();
  return mc::RunTool(app, argc, argv, &common, kOldSpellings, [&] {
    ParseVolume(volume, &options);
    if (search == "epipolar") {
      options.pair_search = mc::PairSearch::kEpipolar;
    } else if (search == "brute-force") {
      options.pair_search = mc::PairSearch::kBruteForce;
    } else {
      throw mc::UsageError("--search must be 'epipolar' or 'brute-force', not '" + search + "'");
    }
    options.threads = common.threads;
    options.command_line = mc::CommandLineString(argc, argv);
    const mc::TriangulateSummary summary = mc::RunTriangulate(options);
    MC_LOG(kInfo) << summary.Report();
  });
}
