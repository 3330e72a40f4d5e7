#include "formats/calibration/wand_file.h"

#include <cmath>

#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

constexpr int kFormatMajor = 1;
const std::vector<std::string> kTopKeys = {"format", "format_version", "markers",
                                           "marker_diameter"};
const std::vector<std::string> kMarkerKeys = {"name", "position"};

Wand Parse(const std::string& text, const std::string& source) {
  const yaml::Node document = yaml::LoadDocument(text, source);
  const yaml::Map top = yaml::DocumentValue(document, &source).AsMap(kTopKeys);
  yaml::CheckFormatHeader(top, "mc.wand", kFormatMajor, "a calibration wand");
  Wand wand;
  const yaml::Value markers = top.Required("markers", "list the wand's three markers");
  const std::vector<yaml::Value> items = markers.AsSequence();
  if (items.size() != 2 && items.size() != 3) {
    markers.Fail("the wand has " + std::to_string(items.size()) + " markers; it needs 2 or 3",
                 "list two or three collinear markers with their positions along the rod (m)");
  }
  wand.marker_count = static_cast<int>(items.size());
  if (wand.marker_count == 2) wand.marker_names = {"end_a", "end_b", ""};
  for (int i = 0; i < wand.marker_count; ++i) {
    const yaml::Map marker = items[i].AsMap(kMarkerKeys);
    wand.marker_names[i] = marker.Required("name").AsName();
    const yaml::Value position = marker.Required("position");
    wand.marker_position_m[i] = position.AsDouble();
    if (i > 0 && !(wand.marker_position_m[i] > wand.marker_position_m[i - 1])) {
      position.Fail("marker positions must increase strictly along the rod",
                    "list the markers from one end to the other");
    }
  }
  const double offset = wand.marker_position_m[0];
  for (int i = 0; i < wand.marker_count; ++i) wand.marker_position_m[i] -= offset;
  if (wand.marker_count == 2) {
    wand.marker_position_m[2] = wand.marker_position_m[1];
    wand.marker_names[2] = "";
  }
  const double middle = wand.marker_position_m[1] / wand.length_m();
  if (wand.marker_count == 3 && std::abs(middle - 0.5) < 0.1 - 1e-9) {
    items[1].Fail("the middle marker sits at " + yaml::FormatDouble(100 * middle) +
                      " % of the rod; it must be at most 40 % or at least 60 % from one end",
                  "use an asymmetric wand (e.g. markers at 0, 0.2 and 0.5 m) so that cameras "
                  "can tell its ends apart");
  }
  if (top.Has("marker_diameter")) {
    const yaml::Value d = top.Get("marker_diameter");
    wand.marker_diameter_m = d.AsDouble();
    if (!(wand.marker_diameter_m > 0)) {
      d.Fail("marker_diameter must be > 0 m", "write the markers' diameter in metres");
    }
  }
  return wand;
}

}  // namespace

Wand Wand::TwoMarker(double length_m) {
  Wand wand;
  wand.marker_count = 2;
  wand.marker_names = {"end_a", "end_b", ""};
  wand.marker_position_m = {0.0, length_m, length_m};
  return wand;
}

Wand ParseWandYaml(const std::string& text, const std::string& source_name) {
  try {
    return Parse(text, source_name);
  } catch (const YAML::Exception& e) {
    yaml::ThrowFromYamlException(e, source_name);
  }
}

Wand ReadWandFile(const std::string& path) { return ParseWandYaml(yaml::ReadTextFile(path), path); }

std::string WandToYaml(const Wand& wand) {
  std::string out = "format: mc.wand\nformat_version: 1\nmarkers:\n";
  for (int i = 0; i < wand.marker_count; ++i) {
    out += "  - {name: " + yaml::FormatString(wand.marker_names[i]) +
           ", position: " + yaml::FormatDouble(wand.marker_position_m[i]) + "}\n";
  }
  out += "marker_diameter: " + yaml::FormatDouble(wand.marker_diameter_m) + "\n";
  return out;
}

}  // namespace mc
