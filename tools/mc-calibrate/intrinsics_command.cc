// `mc-calibrate intrinsics`: registration of the command line; the work is in
// intrinsics_run.cc.
#include "tools/mc-calibrate/intrinsics_command.h"

#include <memory>

#include "tools/mc-calibrate/intrinsics_run.h"

namespace mc {

Subcommand AddIntrinsicsCommand(CLI::App& parent, const CalibrateContext* context) {
  auto options = std::make_shared<CalibrateIntrinsicsOptions>();
  auto camera_sources = std::make_shared<std::vector<std::string>>();
  auto model = std::make_shared<std::string>("k3");
  Subcommand command;
  command.app = parent.add_subcommand(
      "intrinsics",
      "Calibrates each camera's intrinsics (focal, principal point, distortion) from images of "
      "a checkerboard or ChArUco board.\nExample: mc-calibrate intrinsics --board "
      "charuco.board.yaml --camera cam1=img/cam1/ --camera 'cam2=img/cam2_*.png' --into "
      "studio.yaml -o studio.yaml");
  CLI::App& app = *command.app;
  app.add_option("--board", options->board_path, "Board YAML (format: mc.board)")->required();
  app.add_option("--camera", *camera_sources,
                 "ID=IMAGES: a camera's board images, a directory or a quoted glob "
                 "(repeat per camera)")
      ->required();
  app.add_option("-o,--output", options->output_path, "Calibration YAML to write")->required();
  app.add_option("--into", options->into_path,
                 "Calibration YAML to merge into: the cameras' intrinsics are replaced, their "
                 "poses and all other cameras kept");
  app.add_option("--report-out", options->report_path, "Write the report as JSON");
  app.add_option("--distortion", *model,
                 "Distortion model: k3 (k1 k2 p1 p2 k3, for strong distortion) or k1k2 (k3 = 0)")
      ->check(CLI::IsMember({"k3", "k1k2"}))
      ->capture_default_str();
  IntrinsicsOptions& calibration = options->calibration;
  app.add_flag("--fix-principal-point", calibration.fix_principal_point,
               "Hold the principal point at the image centre");
  app.add_flag("--zero-tangential", calibration.zero_tangential, "Hold p1 = p2 = 0");
  app.add_option("--min-corners", calibration.min_corners,
                 "ChArUco corners a view needs to be used")
      ->capture_default_str();
  command.run = [options, camera_sources, model, context] {
    options->threads = context->common->threads;
    options->calibration.distortion =
        *model == "k1k2" ? DistortionModel::kK1K2 : DistortionModel::kK3;
    options->cameras.clear();
    for (const std::string& text : *camera_sources) {
      options->cameras.push_back(ParseCameraSource(text));
    }
    RunCalibrateIntrinsics(*options);
  };
  return command;
}

}  // namespace mc
