#include "formats/calibration/floor_file.h"

#include <Eigen/Geometry>
#include <set>

#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

constexpr int kFormatMajor = 1;
const std::vector<std::string> kTopKeys = {"format", "format_version", "markers"};
const std::vector<std::string> kMarkerKeys = {"name", "position"};

FloorFrame Parse(const std::string& text, const std::string& source) {
  const yaml::Node document = yaml::LoadDocument(text, source);
  const yaml::Map top = yaml::DocumentValue(document, &source).AsMap(kTopKeys);
  yaml::CheckFormatHeader(top, "mc.floor", kFormatMajor, "a floor frame");
  const yaml::Value markers = top.Required("markers", "list the floor frame's markers");
  const std::vector<yaml::Value> items = markers.AsSequence();
  if (items.size() < 3 || items.size() > 8) {
    markers.Fail(
        "the floor frame has " + std::to_string(items.size()) + " markers; it needs 3 to 8",
        "list the L-frame's markers (or 3-4 floor markers) with their world positions");
  }
  FloorFrame floor;
  std::set<std::string> names;
  for (size_t i = 0; i < items.size(); ++i) {
    const yaml::Map map = items[i].AsMap(kMarkerKeys);
    FloorMarker marker;
    const yaml::Value name = map.Required("name");
    marker.name = name.AsName();
    if (!names.insert(marker.name).second) {
      name.Fail("duplicate marker name '" + marker.name + "'", "give every marker its own name");
    }
    const yaml::Value position = map.Required("position");
    marker.position_in_world = position.AsVector3();
    for (const FloorMarker& other : floor.markers) {
      if ((other.position_in_world - marker.position_in_world).norm() < 0.02) {
        position.Fail("marker '" + marker.name + "' is within 2 cm of '" + other.name + "'",
                      "floor markers must be at least 2 cm apart to be told apart");
      }
    }
    floor.markers.push_back(marker);
  }
  // Not all on one line: otherwise the rotation about that line is free.
  const Eigen::Vector3d a = floor.markers[0].position_in_world;
  double widest = 0;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  for (const FloorMarker& m : floor.markers) {
    if ((m.position_in_world - a).norm() > widest) {
      widest = (m.position_in_world - a).norm();
      direction = (m.position_in_world - a).normalized();
    }
  }
  double off_line = 0;
  for (const FloorMarker& m : floor.markers) {
    off_line = std::max(off_line, (m.position_in_world - a).cross(direction).norm());
  }
  if (off_line < 0.02) {
    markers.Fail("the floor markers lie on one line (all within 2 cm of it)",
                 "use an L-frame or markers at three corners: the frame needs two directions");
  }
  return floor;
}

}  // namespace

FloorFrame ParseFloorYaml(const std::string& text, const std::string& source_name) {
  try {
    return Parse(text, source_name);
  } catch (const YAML::Exception& e) {
    yaml::ThrowFromYamlException(e, source_name);
  }
}

FloorFrame ReadFloorFile(const std::string& path) {
  return ParseFloorYaml(yaml::ReadTextFile(path), path);
}

std::string FloorToYaml(const FloorFrame& floor) {
  std::string out = "format: mc.floor\nformat_version: 1\nmarkers:\n";
  for (const FloorMarker& m : floor.markers) {
    out += "  - {name: " + yaml::FormatString(m.name) +
           ", position: " + yaml::FormatVector3(m.position_in_world) + "}\n";
  }
  return out;
}

}  // namespace mc
