#include "pipeline/subject/subject_template.h"

#include <cctype>
#include <filesystem>
#include <map>

#include "core/util/error.h"
#include "formats/subject/bvh.h"
#include "formats/subject/model_file.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

bool EndsWith(const std::string& text, const std::string& suffix) {
  if (text.size() < suffix.size()) return false;
  std::string tail = text.substr(text.size() - suffix.size());
  for (char& c : tail) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return tail == suffix;
}

}  // namespace

void ParseSubjectMarkerSet(const std::string& text, const std::string& source_name,
                           SubjectTemplate* subject_template) {
  Model& model = subject_template->model;
  std::vector<Marker> markers;
  std::vector<char> known;
  try {
    const yaml::Node document = yaml::LoadDocument(text, source_name);
    const yaml::Map top =
        yaml::DocumentValue(document, &source_name).AsMap({"format", "format_version", "markers"});
    yaml::CheckFormatHeader(top, "mc.markerset", 1, "a marker set");
    const yaml::Value list = top.Required("markers", "add a 'markers:' list");
    std::map<std::string, int> seen;
    int index = 0;
    for (const yaml::Value& item : list.AsSequence()) {
      const yaml::Value described(&item.source(), item.node(), item.mark(),
                                  yaml::ItemName(item, "marker", ++index));
      yaml::Map map = described.AsMap({"name", "link", "offset", "weight"});
      Marker marker;
      marker.name = map.Required("name").AsName();
      map.set_what("marker '" + marker.name + "'");
      if (seen.count(marker.name) > 0) {
        map.Get("name").Fail("duplicate marker name '" + marker.name + "' (also marker " +
                                 std::to_string(seen[marker.name]) + ")",
                             "give every marker its own name");
      }
      seen[marker.name] = index;
      const yaml::Value link = map.Required("link");
      const std::string link_name = link.AsName();
      marker.link = model.FindLink(link_name);
      if (marker.link < 0) {
        std::vector<std::string> names;
        for (const Link& l : model.links()) names.push_back(l.name);
        const std::string nearest = yaml::NearestName(link_name, names);
        link.Fail("marker '" + marker.name + "' is on link '" + link_name +
                      "', which the template '" + model.name + "' lacks",
                  nearest.empty() ? "use one of the template's links, or another template"
                                  : "did you mean '" + nearest + "'?");
      }
      const bool has_offset = map.Has("offset");
      if (has_offset) marker.marker_in_link = map.Get("offset").AsVector3();
      if (map.Has("weight")) {
        const yaml::Value weight = map.Get("weight");
        marker.weight = weight.AsDouble();
        if (marker.weight < 0) {
          weight.Fail(weight.what() + " is negative",
                      "use a weight >= 0 (1 is the default; 0 ignores the marker)");
        }
      }
      markers.push_back(marker);
      known.push_back(has_offset ? 1 : 0);
    }
    if (markers.empty()) {
      list.Fail("the marker set has no markers", "list the markers under 'markers:'");
    }
  } catch (const YAML::Exception& e) {
    yaml::ThrowFromYamlException(e, source_name);
  }
  model.ClearMarkers();
  for (Marker& marker : markers) model.AddMarker(std::move(marker));
  subject_template->offset_known = std::move(known);
  subject_template->markers_source = source_name;
}

void ReadSubjectMarkerSet(const std::string& path, SubjectTemplate* subject_template) {
  ParseSubjectMarkerSet(yaml::ReadTextFile(path), path, subject_template);
}

SubjectTemplate LoadSubjectTemplate(const std::string& template_path,
                                    const std::string& markers_path, double bvh_meters_per_unit) {
  SubjectTemplate result;
  if (EndsWith(template_path, ".bvh")) {
    BvhImportOptions options;
    options.meters_per_unit = bvh_meters_per_unit;
    if (const std::string problem = options.Check(); !problem.empty()) {
      throw UsageError("--bvh-units: " + problem);
    }
    result.model = ModelFromBvh(ReadBvhFile(template_path), options);
    if (result.model.name.empty()) {
      result.model.name = std::filesystem::path(template_path).stem().string();
    }
  } else {
    result.model = ReadModelFile(template_path);
  }
  result.offset_known.assign(result.model.num_markers(), 1);
  result.markers_source = template_path;
  if (!markers_path.empty()) ReadSubjectMarkerSet(markers_path, &result);
  if (result.model.num_markers() == 0) {
    throw InputError(template_path, "markers", "the template has no markers",
                     "give a marker set with --markers SET.yaml (mc.markerset)");
  }
  return result;
}

}  // namespace mc
