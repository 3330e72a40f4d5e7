#include "formats/calibration/calibration_file.h"

#include <cmath>
#include <map>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

constexpr int kFormatMajor = 1;
constexpr double kRotationTolerance = 1e-6;

const std::vector<std::string> kTopKeys = {"format",        "format_version", "up_axis",
                                           "frame_rate_hz", "capture_volume", "cameras"};
const std::vector<std::string> kVolumeKeys = {"min", "max"};
const std::vector<std::string> kCameraKeys = {"id",         "serial",     "image_size",
                                              "intrinsics", "distortion", "world_from_camera"};
const std::vector<std::string> kIntrinsicsKeys = {"fx", "fy", "cx", "cy"};
const std::vector<std::string> kPoseKeys = {"rotation", "translation"};
const char* const kAxes[] = {"x", "y", "z", "-x", "-y", "-z"};

Eigen::Matrix3d ReadRotation(const yaml::Value& value, const std::string& camera_id) {
  const std::vector<yaml::Value> rows = value.AsSequence();
  if (rows.size() != 3) {
    value.Fail(value.what() + " has " + std::to_string(rows.size()) + " rows; it needs 3",
               "write the 3x3 matrix as three rows [[r00, r01, r02], [r10, ...], [r20, ...]]");
  }
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    const std::vector<double> row = rows[i].AsDoubles(3);
    for (int j = 0; j < 3; ++j) r(i, j) = row[j];
  }
  const double orthogonality_error =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality_error > kRotationTolerance) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.3g", orthogonality_error);
    value.Fail("camera '" + camera_id +
                   "': world_from_camera.rotation is not orthonormal (max |R^T R - I| = " + text +
                   ", tolerance 1e-6)",
               "write a proper rotation matrix with at least 7 significant digits");
  }
  if (r.determinant() < 0) {
    value.Fail(
        "camera '" + camera_id +
            "': world_from_camera.rotation has determinant -1 (a reflection, not a rotation)",
        "negate one camera axis consistently (x right, y down, z forward)");
  }
  // Project onto SO(3) so that rounding in the file does not accumulate.
  return NearestRotation(r);
}

Camera ReadCamera(const yaml::Value& item, int index,
                  const std::map<std::string, YAML::Mark>& seen) {
  const yaml::Value described(&item.source(), item.node(), item.mark(),
                              yaml::ItemName(item, "camera", index, "id"));
  yaml::Map map = described.AsMap(kCameraKeys);
  Camera camera;
  const yaml::Value id = map.Required("id");
  camera.id = id.AsName();
  map.set_what("camera '" + camera.id + "'");
  if (auto it = seen.find(camera.id); it != seen.end()) {
    id.Fail("duplicate camera id '" + camera.id + "' (first at line " +
                std::to_string(it->second.line + 1) + ")",
            "give every camera its own id");
  }
  if (map.Has("serial")) camera.serial = map.Get("serial").AsString();

  const yaml::Value size = map.Required("image_size", "add 'image_size: [width, height]'");
  const std::vector<yaml::Value> size_items = size.AsSequence();
  if (size_items.size() != 2) {
    size.Fail(size.what() + " has " + std::to_string(size_items.size()) + " values; it needs 2",
              "write [width, height] in pixels");
  }
  camera.width = size_items[0].AsInt();
  camera.height = size_items[1].AsInt();
  if (camera.width <= 0 || camera.height <= 0) {
    size.Fail("camera '" + camera.id + "': image_size " + std::to_string(camera.width) + " x " +
                  std::to_string(camera.height) + " is not positive",
              "write the sensor's width and height in pixels, both > 0");
  }

  const yaml::Map intrinsics = map.Required("intrinsics").AsMap(kIntrinsicsKeys);
  const yaml::Value fx = intrinsics.Required("fx");
  const yaml::Value fy = intrinsics.Required("fy");
  camera.intrinsics.fx = fx.AsDouble();
  camera.intrinsics.fy = fy.AsDouble();
  camera.intrinsics.cx = intrinsics.Required("cx").AsDouble();
  camera.intrinsics.cy = intrinsics.Required("cy").AsDouble();
  if (camera.intrinsics.fx <= 0) {
    fx.Fail("camera '" + camera.id + "': fx must be > 0 (got " +
                yaml::FormatDouble(camera.intrinsics.fx) + ")",
            "write the focal length in pixels");
  }
  if (camera.intrinsics.fy <= 0) {
    fy.Fail("camera '" + camera.id + "': fy must be > 0 (got " +
                yaml::FormatDouble(camera.intrinsics.fy) + ")",
            "write the focal length in pixels");
  }

  if (map.Has("distortion")) {
    const yaml::Value distortion = map.Get("distortion");
    if (distortion.node().IsSequence() && distortion.node().size() != 5) {
      distortion.Fail("camera '" + camera.id + "': distortion has " +
                          std::to_string(distortion.node().size()) + " values; it needs 5",
                      "write [k1, k2, p1, p2, k3] (OpenCV order), 0 for unused terms");
    }
    const std::vector<double> d = distortion.AsDoubles(5);
    camera.intrinsics.k1 = d[0];
    camera.intrinsics.k2 = d[1];
    camera.intrinsics.p1 = d[2];
    camera.intrinsics.p2 = d[3];
    camera.intrinsics.k3 = d[4];
  }

  const yaml::Map pose = map.Required("world_from_camera",
                                      "add 'world_from_camera: {rotation: ..., translation: ...}'")
                             .AsMap(kPoseKeys);
  const Eigen::Matrix3d rotation = ReadRotation(pose.Required("rotation"), camera.id);
  const Eigen::Vector3d translation = pose.Required("translation").AsVector3();
  camera.world_from_camera = Rigid3d(Eigen::Quaterniond(rotation).normalized(), translation);
  return camera;
}

Calibration Parse(const std::string& text, const std::string& source) {
  const yaml::Node document = yaml::LoadDocument(text, source);
  const yaml::Map top = yaml::DocumentValue(document, &source).AsMap(kTopKeys);
  yaml::CheckFormatHeader(top, "mc.calibration", kFormatMajor, "a camera calibration");

  Calibration calibration;
  if (top.Has("up_axis")) {
    const yaml::Value up = top.Get("up_axis");
    calibration.up_axis = up.AsString();
    bool valid = false;
    for (const char* axis : kAxes) valid |= calibration.up_axis == axis;
    if (!valid) {
      up.Fail("up_axis '" + calibration.up_axis + "' is not one of x, y, z, -x, -y, -z",
              "write 'up_axis: z' (or the axis that points up in your world frame)");
    }
  }
  if (top.Has("frame_rate_hz")) {
    const yaml::Value rate = top.Get("frame_rate_hz");
    calibration.frame_rate_hz = rate.AsDouble();
    if (calibration.frame_rate_hz <= 0) {
      rate.Fail(
          "frame_rate_hz must be > 0 (got " + yaml::FormatDouble(calibration.frame_rate_hz) + ")",
          "write the rig's frame rate in Hz, or leave the line out");
    }
  }
  if (top.Has("capture_volume")) {
    const yaml::Map volume = top.Get("capture_volume").AsMap(kVolumeKeys);
    calibration.has_capture_volume = true;
    calibration.volume_min = volume.Required("min").AsVector3();
    const yaml::Value max = volume.Required("max");
    calibration.volume_max = max.AsVector3();
    for (int k = 0; k < 3; ++k) {
      if (calibration.volume_min[k] > calibration.volume_max[k]) {
        max.Fail(std::string("capture_volume min ") + "xyz"[k] + " = " +
                     yaml::FormatDouble(calibration.volume_min[k]) + " is above max " + "xyz"[k] +
                     " = " + yaml::FormatDouble(calibration.volume_max[k]),
                 "swap them: min holds the smaller corner");
      }
    }
  }
  const yaml::Value cameras = top.Required("cameras", "add a 'cameras:' list");
  const std::vector<yaml::Value> items = cameras.AsSequence();
  if (items.empty()) cameras.Fail("the calibration has no cameras", "list at least one camera");
  std::map<std::string, YAML::Mark> seen;
  for (const yaml::Value& item : items) {
    Camera camera = ReadCamera(item, static_cast<int>(calibration.cameras.size()) + 1, seen);
    seen[camera.id] = item.mark();
    calibration.cameras.push_back(std::move(camera));
  }
  return calibration;
}

}  // namespace

int Calibration::FindCamera(const std::string& id) const {
  for (int i = 0; i < static_cast<int>(cameras.size()); ++i) {
    if (cameras[i].id == id) return i;
  }
  return -1;
}

Eigen::Vector3d Calibration::UpVector() const {
  const bool negative = !up_axis.empty() && up_axis[0] == '-';
  const char axis = up_axis.empty() ? 'z' : up_axis.back();
  Eigen::Vector3d up = Eigen::Vector3d::Unit(axis == 'x' ? 0 : axis == 'y' ? 1 : 2);
  return negative ? Eigen::Vector3d(-up) : up;
}

Calibration ParseCalibrationYaml(const std::string& text, const std::string& source_name) {
  try {
    return Parse(text, source_name);
  } catch (const YAML::Exception& e) {
    yaml::ThrowFromYamlException(e, source_name);
  }
}

Calibration ReadCalibrationFile(const std::string& path) {
  return ParseCalibrationYaml(yaml::ReadTextFile(path), path);
}

std::string CalibrationToYaml(const Calibration& calibration) {
  std::string out = "format: mc.calibration\nformat_version: 1\n";
  out += "up_axis: " + yaml::FormatString(calibration.up_axis) + "\n";
  if (calibration.frame_rate_hz > 0) {
    out += "frame_rate_hz: " + yaml::FormatDouble(calibration.frame_rate_hz) + "\n";
  }
  if (calibration.has_capture_volume) {
    out += "capture_volume:\n  min: " + yaml::FormatVector3(calibration.volume_min) +
           "\n  max: " + yaml::FormatVector3(calibration.volume_max) + "\n";
  }
  out += "cameras:\n";
  for (const Camera& camera : calibration.cameras) {
    const CameraIntrinsics& k = camera.intrinsics;
    out += "  - id: " + yaml::FormatString(camera.id) + "\n";
    if (!camera.serial.empty()) out += "    serial: " + yaml::FormatString(camera.serial) + "\n";
    out += "    image_size: [" + std::to_string(camera.width) + ", " +
           std::to_string(camera.height) + "]\n";
    out += "    intrinsics: {fx: " + yaml::FormatDouble(k.fx) +
           ", fy: " + yaml::FormatDouble(k.fy) + ", cx: " + yaml::FormatDouble(k.cx) +
           ", cy: " + yaml::FormatDouble(k.cy) + "}\n";
    const double distortion[5] = {k.k1, k.k2, k.p1, k.p2, k.k3};
    out += "    distortion: " + yaml::FormatDoubles(distortion, 5) + "\n";
    const Eigen::Matrix3d r = camera.world_from_camera.RotationMatrix();
    out += "    world_from_camera:\n      rotation: [";
    for (int i = 0; i < 3; ++i) {
      const double row[3] = {r(i, 0), r(i, 1), r(i, 2)};
      out += (i > 0 ? ", " : "") + yaml::FormatDoubles(row, 3);
    }
    out +=
        "]\n      translation: " + yaml::FormatVector3(camera.world_from_camera.translation) + "\n";
  }
  return out;
}

void WriteCalibrationFile(const std::string& path, const Calibration& calibration) {
  yaml::WriteTextFileAtomically(path, CalibrationToYaml(calibration));
}

}  // namespace mc
