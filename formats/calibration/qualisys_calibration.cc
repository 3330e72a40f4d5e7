#include "formats/calibration/qualisys_calibration.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string_view>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "formats/xml/simple_xml.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

// Qualisys reports intrinsics in sub-pixels: 64 per sensor pixel.
constexpr double kSubpixelsPerPixel = 64.0;

std::string Place(const XmlElement& element) { return "line " + std::to_string(element.line); }

class CameraReader {
 public:
  CameraReader(const XmlElement& camera, std::string label, const std::string& source)
      : camera_(camera), label_(std::move(label)), source_(source) {}

  const XmlElement& Element(const char* name) const {
    const XmlElement* child = camera_.Child(name);
    if (!child) {
      throw InputError(source_, Place(camera_), label_ + " has no <" + std::string(name) + ">",
                       "export the calibration again from QTM; every camera needs <fov_marker>, "
                       "<transform> and <intrinsic>");
    }
    return *child;
  }

  double Number(const XmlElement& element, const char* attribute) const {
    const std::string* text = element.Attribute(attribute);
    if (!text) {
      throw InputError(source_, Place(element),
                       label_ + ": <" + element.name + "> has no attribute '" + attribute + "'",
                       "export the calibration again from QTM (this attribute is part of every "
                       "export)");
    }
    errno = 0;
    char* end = nullptr;
    const double value = std::strtod(text->c_str(), &end);
    while (end && *end && std::isspace(static_cast<unsigned char>(*end))) ++end;
    if (text->empty() || end == text->c_str() || *end != '\0' || errno == ERANGE ||
        !std::isfinite(value)) {
      throw InputError(source_, Place(element),
                       label_ + ": <" + element.name + " " + attribute + "=\"" + *text +
                           "\"> is not a finite number",
                       "write a decimal number such as 1460.23");
    }
    return value;
  }

 private:
  const XmlElement& camera_;
  std::string label_;
  const std::string& source_;
};

Camera ReadCamera(const XmlElement& element, int index, const std::string& source,
                  const QualisysImportOptions& options) {
  const std::string* serial = element.Attribute("serial");
  const std::string label =
      "camera " + std::to_string(index + 1) + (serial ? " (serial " + *serial + ")" : "");
  const CameraReader reader(element, label, source);
  Camera camera;
  if (serial && !serial->empty()) {
    camera.serial = *serial;
    // Qualisys serials are numbers; an id should read as a name.
    camera.id = std::isdigit(static_cast<unsigned char>((*serial)[0])) ? "cam_" + *serial : *serial;
  } else {
    char id[32];
    std::snprintf(id, sizeof(id), "cam_%02d", index + 1);
    camera.id = id;
  }
  if (const std::string* rotation = element.Attribute("viewrotation");
      rotation && !rotation->empty() && *rotation != "0") {
    throw InputError(
        source, Place(element),
        label + " has viewrotation=\"" + *rotation + "\": rotated camera views are not supported",
        "set the camera's image rotation to 0 in QTM and export the calibration "
        "again");
  }

  const XmlElement& fov = reader.Element("fov_marker");
  const double left = reader.Number(fov, "left"), top = reader.Number(fov, "top");
  camera.width = static_cast<int>(std::lround(reader.Number(fov, "right") - left + 1));
  camera.height = static_cast<int>(std::lround(reader.Number(fov, "bottom") - top + 1));
  if (camera.width <= 0 || camera.height <= 0) {
    throw InputError(source, Place(fov), label + ": <fov_marker> gives an empty image",
                     "right must be >= left and bottom >= top (sensor pixels)");
  }

  const XmlElement& intrinsic = reader.Element("intrinsic");
  CameraIntrinsics& k = camera.intrinsics;
  k.fx = reader.Number(intrinsic, "focalLengthU") / kSubpixelsPerPixel;
  k.fy = reader.Number(intrinsic, "focalLengthV") / kSubpixelsPerPixel;
  k.cx = reader.Number(intrinsic, "centerPointU") / kSubpixelsPerPixel - left;
  k.cy = reader.Number(intrinsic, "centerPointV") / kSubpixelsPerPixel - top;
  if (!(k.fx > 0 && k.fy > 0)) {
    throw InputError(source, Place(intrinsic),
                     label + ": focalLengthU and focalLengthV must be > 0",
                     "export a calibrated camera");
  }
  if (intrinsic.Attribute("skew") && reader.Number(intrinsic, "skew") != 0) {
    throw InputError(source, Place(intrinsic), label + " has a non-zero skew",
                     "skew is not supported (this project's camera model is OpenCV's pinhole "
                     "model with k1 k2 p1 p2 k3)");
  }
  const double distortion_scale = options.raw_distortion ? 1.0 : 1.0 / kSubpixelsPerPixel;
  k.k1 = reader.Number(intrinsic, "radialDistortion1") * distortion_scale;
  k.k2 = reader.Number(intrinsic, "radialDistortion2") * distortion_scale;
  k.k3 = intrinsic.Attribute("radialDistortion3")
             ? reader.Number(intrinsic, "radialDistortion3") * distortion_scale
             : 0.0;
  k.p1 = reader.Number(intrinsic, "tangentalDistortion1") * distortion_scale;
  k.p2 = reader.Number(intrinsic, "tangentalDistortion2") * distortion_scale;

  const XmlElement& transform = reader.Element("transform");
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const std::string name = "r" + std::to_string(i + 1) + std::to_string(j + 1);
      r(i, j) = reader.Number(transform, name.c_str());
    }
  }
  const double error = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (error > 1e-6 || r.determinant() < 0) {
    throw InputError(source, Place(transform),
                     label +
                         ": r11..r33 of <transform> are not a rotation matrix (orthonormality "
                         "error " +
                         yaml::FormatDouble(error) + ")",
                     "export the calibration again from QTM");
  }
  r = NearestRotation(r);
  const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Vector3d centre(reader.Number(transform, "x"), reader.Number(transform, "y"),
                               reader.Number(transform, "z"));
  camera.world_from_camera = Rigid3d((flip * r).transpose(), centre / 1000.0);
  return camera;
}

}  // namespace

bool LooksLikeXml(const std::string& text) {
  const size_t start = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;  // byte order mark
  for (char c : std::string_view(text).substr(start)) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    return c == '<';
  }
  return false;
}

Calibration ParseQualisysCalibration(const std::string& text, const std::string& source_name,
                                     const QualisysImportOptions& options) {
  const std::unique_ptr<XmlElement> root = ParseXml(
      text, source_name,
      "the file is not well-formed XML: export the calibration again (QTM: Calibration > Export)");
  if (root->name != "calibration") {
    throw InputError(source_name, Place(*root),
                     "the root element is <" + root->name + ">, not <calibration>",
                     "give a Qualisys calibration export (.qca.txt)");
  }
  const XmlElement* cameras = root->Child("cameras");
  if (!cameras) {
    throw InputError(source_name, Place(*root), "<calibration> has no <cameras>",
                     "give a Qualisys calibration export (.qca.txt) with its cameras");
  }
  Calibration calibration;
  int index = 0;
  for (const XmlElement* element : cameras->Children("camera")) {
    const std::string* active = element->Attribute("active");
    if (active && *active == "0") {
      ++index;
      continue;
    }
    Camera camera = ReadCamera(*element, index++, source_name, options);
    if (calibration.FindCamera(camera.id) >= 0) {
      throw InputError(source_name, Place(*element), "duplicate camera '" + camera.id + "'",
                       "give every camera its own serial");
    }
    calibration.cameras.push_back(std::move(camera));
  }
  if (calibration.cameras.empty()) {
    throw InputError(source_name, Place(*cameras), "no active <camera> in <cameras>",
                     "export a calibration with at least one active camera");
  }
  return calibration;
}

Calibration ReadQualisysCalibrationFile(const std::string& path,
                                        const QualisysImportOptions& options) {
  return ParseQualisysCalibration(yaml::ReadTextFile(path), path, options);
}

}  // namespace mc
