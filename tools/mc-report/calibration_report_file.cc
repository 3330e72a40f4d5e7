#include "tools/mc-report/calibration_report_file.h"

#include <cmath>
#include <limits>

#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

// A mapping that accepts any keys (a report reader ignores members it does
// not know).
yaml::Map AnyKeys(const yaml::Value& value) {
  std::vector<std::string> keys;
  const yaml::Node& node = value.node();
  for (size_t i = 0; i < node.size() && node.IsMap(); ++i) {
    // As yaml-cpp's as<std::string>(): "null" for a null key, a list or
    // mapping as key refused (AsMap names it).
    const yaml::Node key = node.Key(i);
    if (key.IsNull()) {
      keys.push_back("null");
    } else if (key.IsScalar()) {
      keys.push_back(key.Scalar());
    } else {
      throw YAML::TypedBadConversion<std::string>(key.Mark());
    }
  }
  return value.AsMap(keys);
}

// A number, NaN for null (the report's "no value"), `fallback` when absent.
double Number(const yaml::Map& map, const std::string& key, double fallback) {
  if (!map.Has(key)) return fallback;
  const yaml::Value value = map.Get(key);
  if (value.node().IsNull()) return std::numeric_limits<double>::quiet_NaN();
  return value.AsDouble();
}

}  // namespace

CalibrationReportData ReadCalibrationReportFile(const std::string& path) {
  const std::string text = yaml::ReadTextFile(path);
  CalibrationReportData report;
  report.path = path;
  try {
    const yaml::Node document = yaml::LoadDocument(text, path);
    const yaml::Map top = AnyKeys(yaml::DocumentValue(document, &path));
    yaml::CheckFormatHeader(top, "mc.calibration_report", 1,
                            "a camera calibration report (mc-calibrate cameras --report)");
    report.rms_px = Number(top, "rms_px", std::numeric_limits<double>::quiet_NaN());
    const std::vector<yaml::Value> cameras = top.Required("cameras").AsSequence();
    for (const yaml::Value& item : cameras) {
      const yaml::Map camera = AnyKeys(item);
      CalibrationReportCamera c;
      c.id = camera.Required("id").AsName();
      c.rms_px = Number(camera, "rms_px", std::numeric_limits<double>::quiet_NaN());
      c.coverage = Number(camera, "coverage", std::numeric_limits<double>::quiet_NaN());
      c.ray_accuracy_mm =
          Number(camera, "ray_accuracy_mm", std::numeric_limits<double>::quiet_NaN());
      c.sightings = camera.Has("sightings") ? camera.Get("sightings").AsInt() : 0;
      c.samples = camera.Has("samples") ? camera.Get("samples").AsInt() : 0;
      c.outliers = camera.Has("outliers") ? camera.Get("outliers").AsInt() : 0;
      report.cameras.push_back(std::move(c));
    }
    if (top.Has("warnings")) {
      for (const yaml::Value& w : top.Get("warnings").AsSequence())
        report.warnings.push_back(w.AsString());
    }
  } catch (const YAML::Exception& e) {
    yaml::ThrowFromYamlException(e, path);
  }
  return report;
}

}  // namespace mc
