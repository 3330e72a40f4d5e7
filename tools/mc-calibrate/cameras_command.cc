// `mc-calibrate cameras`: registration of the command line; the work is in
// wand_calibration.cc.
#include "tools/mc-calibrate/cameras_command.h"

#include <array>
#include <memory>

#include "core/util/error.h"
#include "core/util/log.h"
#include "formats/calibration/qualisys_calibration.h"
#include "formats/calibration/toml_calibration.h"
#include "formats/yaml/yaml_fields.h"
#include "tools/mc-calibrate/wand_calibration.h"

namespace mc {

std::vector<Subcommand> AddCamerasCommands(CLI::App& parent, const CalibrateContext* context) {
  auto options = std::make_shared<CalibrateCamerasOptions>();
  Subcommand cameras;
  cameras.app = parent.add_subcommand(
      "cameras",
      "Calibrates every camera of the studio from a wand wave: wand detection, initial poses "
      "(essential matrix, PnP), bundle adjustment of poses, intrinsics and wand poses.\n"
      "Example: mc-calibrate cameras --wand wand.yaml --intrinsics rig.yaml wave.c2d.h5 -o "
      "studio.yaml --report-out report.json");
  CLI::App& app = *cameras.app;
  app.add_option("WAND_TRIAL", options->wand_trial_path,
                 "Centroids file of the wand wave (from mc-centroid)")
      ->required();
  app.add_option("--wand", options->wand_path, "Wand YAML (three collinear markers)")->required();
  app.add_option("-o,--output", options->output_path, "Calibration YAML to write")->required();
  app.add_option("--intrinsics", options->intrinsics_path,
                 "Calibration YAML with each camera's initial intrinsics (poses ignored); "
                 "default: focal = image width, no distortion");
  app.add_option("--report-out", options->report_path, "Write the report as JSON");
  app.add_option("--floor", options->floor_trial_path,
                 "Centroids file of a static floor-frame trial: sets origin, axes and up");
  app.add_option("--floor-frame", options->floor_frame_path,
                 "Floor frame YAML (its markers' world positions; with --floor)");
  app.add_option("--refine", options->refine_path,
                 "Start from this calibration of the same cameras (e.g. after a camera was "
                 "bumped): no essential matrix, its intrinsics, its world frame kept; the "
                 "report names the cameras that moved");
  app.add_option("--moved-mm", options->moves.moved_mm,
                 "--refine: a camera whose centre shifted more than this moved")
      ->capture_default_str();
  app.add_option("--moved-deg", options->moves.moved_deg,
                 "--refine: a camera that turned more than this moved")
      ->capture_default_str();
  app.add_option("--min-sightings", options->min_sightings, "Wand sightings each camera needs")
      ->capture_default_str();
  auto& adjustment = options->adjustment;
  app.add_flag("!--fix-focal", adjustment.refine_focal_length, "Hold fx, fy");
  app.add_flag("!--fix-principal-point", adjustment.refine_principal_point, "Hold cx, cy");
  app.add_flag("!--fix-distortion", adjustment.refine_distortion, "Hold k1, k2, p1, p2");
  app.add_flag("--refine-k3", adjustment.refine_k3, "Also estimate k3");
  app.add_option("--outlier-sigmas", adjustment.outlier_sigmas,
                 "Drop observations beyond this many robust SDs")
      ->capture_default_str();
  app.add_option("--rounds", adjustment.max_rounds, "Most outlier-rejection rounds")
      ->capture_default_str();
  cameras.run = [options, context] {
    options->threads = context->common->threads;
    const CalibrateCamerasSummary summary = RunCalibrateCameras(*options);
    MC_LOG(kInfo) << "mc-calibrate cameras: " << summary.calibration.cameras.size()
                  << " cameras -> " << options->output_path << "\n"
                  << summary.report.Report();
  };

  // `mc-calibrate import`: another system's calibration -> our YAML.
  struct ImportOptions {
    std::string input_path, output_path;
    QualisysImportOptions qualisys;
  };
  auto import_options = std::make_shared<ImportOptions>();
  Subcommand import_command;
  import_command.app = parent.add_subcommand(
      "import",
      "Converts another system's calibration to the calibration YAML: a Qualisys export "
      "(.qca.txt, XML) or an OpenCV/anipose/Pose2Sim or caliscope TOML file (told apart by "
      "their content).\nExample: mc-calibrate import Calib.qca.txt -o studio.yaml");
  import_command.app
      ->add_option("CALIBRATION", import_options->input_path,
                   "Qualisys .qca.txt or TOML calibration file")
      ->required();
  import_command.app
      ->add_option("-o,--output", import_options->output_path, "Calibration YAML to write")
      ->required();
  import_command.app->add_flag(
      "--qualisys-raw-distortion", import_options->qualisys.raw_distortion,
      "Qualisys: keep the distortion coefficients as written instead of / 64 (Pose2Sim's "
      "convention, the default)");
  import_command.run = [import_options] {
    const std::string& path = import_options->input_path;
    const std::string text = yaml::ReadTextFile(path);
    const bool qualisys = LooksLikeXml(text);
    const Calibration calibration =
        qualisys ? ParseQualisysCalibration(text, path, import_options->qualisys)
                 : ParseTomlCalibration(text, path);
    WriteCalibrationFile(import_options->output_path, calibration);
    MC_LOG(kInfo) << "mc-calibrate import: " << calibration.cameras.size() << " cameras ("
                  << (qualisys ? "Qualisys" : "TOML") << ") -> " << import_options->output_path;
  };

  // `mc-calibrate export`: our YAML -> another system's convention.
  auto export_options = std::make_shared<std::array<std::string, 3>>();
  (*export_options)[2] = "toml";
  Subcommand export_command;
  export_command.app = parent.add_subcommand(
      "export",
      "Writes a calibration YAML in another system's convention: the OpenCV/anipose/Pose2Sim "
      "TOML (camera_from_world as a Rodrigues vector and a translation in m).\nExample: "
      "mc-calibrate export studio.yaml -o Calib.toml");
  export_command.app->add_option("CALIBRATION", (*export_options)[0], "Calibration YAML")
      ->required();
  export_command.app->add_option("-o,--output", (*export_options)[1], "File to write")->required();
  export_command.app->add_option("--to", (*export_options)[2], "Convention")
      ->check(CLI::IsMember({"toml"}))
      ->capture_default_str();
  export_command.run = [export_options] {
    const Calibration calibration = ReadCalibrationFile((*export_options)[0]);
    WriteTomlCalibrationFile((*export_options)[1], calibration);
    MC_LOG(kInfo) << "mc-calibrate export: " << calibration.cameras.size() << " cameras (TOML) -> "
                  << (*export_options)[1];
  };
  return {cameras, import_command, export_command};
}

}  // namespace mc
