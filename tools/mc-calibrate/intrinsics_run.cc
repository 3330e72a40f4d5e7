#include "tools/mc-calibrate/intrinsics_run.h"

#include <glob.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "core/util/error.h"
#include "core/util/json_object.h"
#include "core/util/log.h"
#include "core/util/parallel.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

bool IsImageFile(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  static const std::set<std::string> kExtensions = {".png",  ".pgm", ".ppm",  ".jpg",
                                                    ".jpeg", ".tif", ".tiff", ".bmp"};
  return kExtensions.count(ext) > 0;
}

struct Detection {
  IntrinsicsViewInput input;
  int width = 0, height = 0;
};

}  // namespace

std::pair<std::string, std::string> ParseCameraSource(const std::string& text) {
  const size_t equals = text.find('=');
  if (equals == std::string::npos || equals == 0 || equals + 1 == text.size()) {
    throw UsageError("--camera '" + text +
                     "': write CAMERA_ID=IMAGES, e.g. cam1=images/cam1/ or 'cam1=img/cam1_*.png'");
  }
  return {text.substr(0, equals), text.substr(equals + 1)};
}

std::vector<std::string> ListCalibrationImages(const std::string& source,
                                               const std::string& camera_id) {
  std::vector<std::string> files;
  std::error_code error;
  if (std::filesystem::is_directory(source, error)) {
    for (const auto& entry : std::filesystem::directory_iterator(source, error)) {
      if (entry.is_regular_file() && IsImageFile(entry.path()))
        files.push_back(entry.path().string());
    }
    if (files.empty()) {
      throw InputError(source, "camera " + camera_id, "the directory holds no image files",
                       "put the board images there as .png or .pgm (or give a glob pattern)");
    }
  } else {
    glob_t matches{};
    const int status = glob(source.c_str(), GLOB_ERR, nullptr, &matches);
    for (size_t i = 0; status == 0 && i < matches.gl_pathc; ++i) {
      if (std::filesystem::is_regular_file(matches.gl_pathv[i], error)) {
        files.push_back(matches.gl_pathv[i]);
      }
    }
    globfree(&matches);
    if (files.empty()) {
      throw InputError(source, "camera " + camera_id,
                       "no image file matches (neither a directory nor a glob with matches)",
                       "give a directory of images or a pattern such as 'img/cam1_*.png' "
                       "(quoted, so that the shell leaves it alone)");
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

CalibrateIntrinsicsSummary RunCalibrateIntrinsics(const CalibrateIntrinsicsOptions& options) {
  if (options.cameras.empty()) throw UsageError("give at least one --camera ID=IMAGES");
  if (options.output_path.empty()) throw UsageError("give the calibration to write (-o)");
  options.calibration.Validate();
  std::set<std::string> ids;
  for (const auto& [id, source] : options.cameras) {
    if (!ids.insert(id).second) throw UsageError("camera '" + id + "' is given twice");
  }
  const Board board = ReadBoardFile(options.board_path);
  // Read the file to merge into first: a wrong camera name fails before the work.
  Calibration calibration;
  if (!options.into_path.empty()) {
    calibration = ReadCalibrationFile(options.into_path);
    for (const auto& [id, source] : options.cameras) {
      if (calibration.FindCamera(id) < 0) {
        std::string names;
        for (const Camera& c : calibration.cameras) names += (names.empty() ? "" : ", ") + c.id;
        throw InputError(options.into_path, "cameras",
                         "there is no camera '" + id + "' to merge the intrinsics into",
                         "use one of its cameras' ids (" + names + ") in --camera ID=IMAGES");
      }
    }
  }
  const BoardDetector detector(board);
  const int min_corners = board.type == BoardType::kCharuco
                              ? std::min(options.calibration.min_corners, board.NumCorners())
                              : board.NumCorners();

  CalibrateIntrinsicsSummary summary;
  for (const auto& [id, source] : options.cameras) {
    const std::vector<std::string> files = ListCalibrationImages(source, id);
    std::vector<Detection> detections(files.size());
    ParallelFor(
        0, static_cast<int64_t>(files.size()), options.threads, [&](int64_t i, int /*worker*/) {
          Detection& d = detections[i];
          d.input.name = std::filesystem::path(files[i]).filename().string();
          const cv::Mat image = cv::imread(files[i], cv::IMREAD_GRAYSCALE);
          if (image.empty()) {
            throw InputError(files[i], "camera " + id, "the file cannot be read as an image",
                             "remove it, or convert it to PNG or PGM");
          }
          d.width = image.cols;
          d.height = image.rows;
          d.input.detected =
              detector.Detect(image, min_corners, &d.input.view, &d.input.rejected_why);
        });
    const int width = detections[0].width, height = detections[0].height;
    std::vector<IntrinsicsViewInput> inputs;
    for (Detection& d : detections) {
      if (d.width != width || d.height != height) {
        d.input.detected = false;
        d.input.rejected_why = "image size " + std::to_string(d.width) + "x" +
                               std::to_string(d.height) + " differs from the first image's " +
                               std::to_string(width) + "x" + std::to_string(height);
      }
      inputs.push_back(std::move(d.input));
    }
    IntrinsicsSummary camera_summary =
        CalibrateIntrinsics(board, id, source, width, height, inputs, options.calibration);
    if (!options.into_path.empty()) {
      Camera& camera = calibration.cameras[calibration.FindCamera(id)];
      if (camera.width != width || camera.height != height) {
        throw InputError(options.into_path, "camera " + id,
                         "its image size is " + std::to_string(camera.width) + "x" +
                             std::to_string(camera.height) + " but the board images are " +
                             std::to_string(width) + "x" + std::to_string(height),
                         "calibrate from images at the camera's full capture resolution");
      }
      camera.intrinsics = camera_summary.intrinsics;
    } else {
      Camera camera;
      camera.id = id;
      camera.width = width;
      camera.height = height;
      camera.intrinsics = camera_summary.intrinsics;  // pose: identity, for `cameras` to find
      calibration.cameras.push_back(camera);
    }
    MC_LOG(kInfo) << camera_summary.Report();
    summary.cameras.push_back(std::move(camera_summary));
  }
  WriteCalibrationFile(options.output_path, calibration);
  summary.calibration = calibration;
  if (!options.report_path.empty()) {
    yaml::WriteTextFileAtomically(options.report_path, summary.Json() + "\n");
  }
  return summary;
}

std::string CalibrateIntrinsicsSummary::Report() const {
  std::string out;
  for (const IntrinsicsSummary& camera : cameras) out += camera.Report();
  return out;
}

std::string CalibrateIntrinsicsSummary::Json() const {
  std::vector<std::string> camera_json;
  for (const IntrinsicsSummary& camera : cameras) camera_json.push_back(camera.Json());
  return JsonObject()
      .Add("format", "mc.intrinsics_report")
      .Add("format_version", 1)
      .AddJson("cameras", JsonArray(camera_json))
      .str();
}

}  // namespace mc
