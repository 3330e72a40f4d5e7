#include "formats/subject/model_file.h"

#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kFormatMajor = 1;
constexpr double kDegPerRad = 180.0 / kPi;
constexpr double kRadPerDeg = kPi / 180.0;

const std::vector<std::string> kModelKeys = {"format", "format_version", "name",  "angle_unit",
                                             "links",  "markers",        "decoys"};
const std::vector<std::string> kMarkerSetKeys = {"format", "format_version", "markers"};
const std::vector<std::string> kMarkerKeys = {"name", "link", "offset", "weight"};
const std::vector<std::string> kCapsuleKeys = {"start", "end", "radius"};
const char* const kJointTypes = "free, ball, universal, hinge, slider, fixed";

bool HasAxis(JointType type) {
  return type == JointType::kHinge || type == JointType::kSlider || type == JointType::kUniversal;
}

std::vector<std::string> LinkKeys(JointType type) {
  std::vector<std::string> keys = {"name", "parent", "joint", "offset", "orientation"};
  if (HasAxis(type)) keys.push_back("axis");
  if (type == JointType::kUniversal) keys.push_back("axis2");
  if (type != JointType::kFixed) {
    keys.push_back("default");
    keys.push_back("limits");
    keys.push_back("coordinates");
  }
  if (type == JointType::kHinge || type == JointType::kSlider) {
    keys.push_back("coupled_before");
    keys.push_back("coupled_after");
  }
  keys.push_back("capsule");
  return keys;
}

// Every key a link may have with some joint type (the first pass, before the
// joint type is known).
const std::vector<std::string> kAllLinkKeys = {
    "name",    "parent", "joint",       "offset",         "orientation",   "axis",   "axis2",
    "default", "limits", "coordinates", "coupled_before", "coupled_after", "capsule"};
std::string LineOf(const YAML::Mark& mark) {
  return "line " + std::to_string(mark.line < 0 ? 1 : mark.line + 1);
}

// The short coordinate names of a joint type, for messages ("rx, ry, rz").
std::string CoordinateList(const Model& model, int link) {
  std::string out;
  const Link& l = model.link(link);
  for (int k = 0; k < l.num_dof; ++k) {
    if (k > 0) out += ", ";
    const std::string& name = model.dof(l.first_dof + k).name;
    out += name.substr(name.rfind('.') + 1);
  }
  return out;
}

Eigen::Vector3d ReadAxis(const yaml::Value& value, const std::string& link_name) {
  const Eigen::Vector3d axis = value.AsVector3();
  const double norm = axis.norm();
  if (!(norm > 1e-12)) {
    value.Fail(value.what() + " is the zero vector",
               "give the joint axis of link '" + link_name + "' a direction, e.g. [0, 1, 0]");
  }
  return axis / norm;
}

const std::vector<std::string> kCoupledKeys = {"motion", "axis", "function"};
const std::vector<std::string> kFunctionKeys = {"polynomial", "spline_x", "spline_y", "scale"};

std::vector<double> ReadDoubles(const yaml::Value& value) {
  std::vector<double> out;
  for (const yaml::Value& item : value.AsSequence()) out.push_back(item.AsDouble());
  return out;
}

// A coupled axis (core/kinematics/model.h): {motion: rotation | translation,
// axis: [x, y, z], function: {polynomial: [c0, c1, ...]} or {spline_x: [...],
// spline_y: [...]}, optional scale}. Functions are in SI units (rad, m).
std::vector<CoupledAxis> ReadCoupledAxes(const yaml::Value& list, const std::string& link_name) {
  std::vector<CoupledAxis> axes;
  for (const yaml::Value& item : list.AsSequence()) {
    const yaml::Map map = item.AsMap(kCoupledKeys);
    CoupledAxis coupled;
    const yaml::Value motion = map.Required("motion", "add 'motion: rotation' or 'translation'");
    const std::string motion_text = motion.AsString();
    if (motion_text != "rotation" && motion_text != "translation") {
      motion.Fail("motion '" + motion_text + "' of a coupled axis of link '" + link_name +
                      "' is neither 'rotation' nor 'translation'",
                  "write 'motion: rotation' or 'motion: translation'");
    }
    coupled.rotation = motion_text == "rotation";
    coupled.axis = ReadAxis(map.Required("axis", "add 'axis: [x, y, z]'"), link_name);
    const yaml::Value function_value =
        map.Required("function", "add 'function: {polynomial: [...]}' or a spline");
    const yaml::Map function = function_value.AsMap(kFunctionKeys);
    const double scale = function.Has("scale") ? function.Get("scale").AsDouble() : 1.0;
    try {
      if (function.Has("polynomial")) {
        coupled.function =
            CoordinateFunction::Polynomial(ReadDoubles(function.Get("polynomial")), scale);
      } else {
        coupled.function = CoordinateFunction::Spline(
            ReadDoubles(function.Required("spline_x", "add 'polynomial' or 'spline_x'/'spline_y'")),
            ReadDoubles(function.Required("spline_y", "add 'spline_y'")), scale);
      }
    } catch (const std::invalid_argument& e) {
      function_value.Fail(std::string("the function of a coupled axis of link '") + link_name +
                              "' is invalid: " + e.what(),
                          "correct the function's values");
    }
    axes.push_back(std::move(coupled));
  }
  return axes;
}

std::string CoupledAxesToYaml(const std::vector<CoupledAxis>& axes) {
  std::string out;
  for (const CoupledAxis& coupled : axes) {
    const CoordinateFunction& f = coupled.function;
    out += std::string("      - {motion: ") + (coupled.rotation ? "rotation" : "translation") +
           ", axis: " + yaml::FormatVector3(coupled.axis) + ", function: {";
    if (f.kind() == CoordinateFunction::Kind::kPolynomial) {
      out += "polynomial: " + yaml::FormatDoubles(f.coefficients().data(),
                                                  static_cast<int>(f.coefficients().size()));
    } else {
      out += "spline_x: " +
             yaml::FormatDoubles(f.knots_x().data(), static_cast<int>(f.knots_x().size())) +
             ", spline_y: " +
             yaml::FormatDoubles(f.knots_y().data(), static_cast<int>(f.knots_y().size()));
    }
    if (f.scale() != 1.0) out += ", scale: " + yaml::FormatDouble(f.scale());
    out += "}}\n";
  }
  return out;
}

// Rotation vector <-> unit quaternion directly, without a matrix in between:
// the orientation round trip then loses no more than the degree conversion.
Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  if (angle < 1e-300) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, r / angle));
}

Eigen::Vector3d RotationVectorFromQuaternion(Eigen::Quaterniond q) {
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s == 0) return Eigen::Vector3d::Zero();
  return q.vec() * (2.0 * std::atan2(s, q.w()) / s);
}

// The first pass over the links: names and parent names, with their places.
struct LinkEntry {
  yaml::Map map;
  std::string name;
  std::optional<yaml::Value> parent;  // the 'parent' value, when present
};

// Follows parent names from `start`; returns the chain of names when it comes
// back to `target` (a cycle through target), else an empty vector.
std::vector<std::string> FindCycle(const std::vector<LinkEntry>& entries,
                                   const std::map<std::string, int>& index_of, int target,
                                   int start) {
  std::vector<std::string> chain = {entries[target].name};
  int current = start;
  for (size_t steps = 0; steps <= entries.size(); ++steps) {
    chain.push_back(entries[current].name);
    if (current == target) return chain;
    if (!entries[current].parent) return {};
    auto it = index_of.find(entries[current].parent->node().Scalar());
    if (it == index_of.end()) return {};
    current = it->second;
  }
  return {};
}

std::string JoinChain(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += " -> ";
    out += "'" + names[i] + "'";
  }
  return out;
}

// Reads a list of markers (model or marker-set file) against `model`'s links.
std::vector<Marker> ReadMarkers(const yaml::Value& list, const Model& model) {
  std::vector<Marker> markers;
  std::map<std::string, YAML::Mark> seen;
  int index = 0;
  for (const yaml::Value& item : list.AsSequence()) {
    const yaml::Value described(&item.source(), item.node(), item.mark(),
                                yaml::ItemName(item, "marker", ++index));
    yaml::Map map = described.AsMap(kMarkerKeys);
    Marker marker;
    marker.name = map.Required("name").AsName();
    map.set_what("marker '" + marker.name + "'");
    if (auto it = seen.find(marker.name); it != seen.end()) {
      map.Get("name").Fail("duplicate marker name '" + marker.name + "' (first defined at " +
                               LineOf(it->second) + ")",
                           "give every marker its own name");
    }
    seen[marker.name] = item.mark();
    const yaml::Value link = map.Required("link");
    const std::string link_name = link.AsName();
    marker.link = model.FindLink(link_name);
    if (marker.link < 0) {
      std::vector<std::string> names;
      for (const Link& l : model.links()) names.push_back(l.name);
      const std::string nearest = yaml::NearestName(link_name, names);
      link.Fail("marker '" + marker.name + "' is on unknown link '" + link_name + "'",
                nearest.empty() ? "use the name of one of the model's links"
                                : "did you mean '" + nearest + "'?");
    }
    marker.marker_in_link = map.Required("offset").AsVector3();
    if (map.Has("weight")) {
      const yaml::Value weight = map.Get("weight");
      marker.weight = weight.AsDouble();
      if (marker.weight < 0) {
        weight.Fail(weight.what() + " is negative (" + yaml::FormatDouble(marker.weight) + ")",
                    "use a weight >= 0 (1 is the default; 0 ignores the marker)");
      }
    }
    markers.push_back(marker);
  }
  return markers;
}

// Reads `default` or `limits` values of one coordinate: angles in the file's
// unit, translations in metres.
double CoordinateScale(const Model& model, int dof, double angle_scale) {
  return model.dof(dof).rotational ? angle_scale : 1.0;
}

void ReadLinkDetails(const LinkEntry& entry, int link_index, double angle_scale, Model* model) {
  const Link& link = model->link(link_index);
  const yaml::Map& map = entry.map;
  const int n = link.num_dof;
  const std::string type_name = ToString(link.joint.type);
  auto count_problem = [&](const yaml::Value& value, const std::string& field) {
    value.Fail(value.what() + " has " + std::to_string(value.node().size()) + " values; a " +
                   type_name + " joint has " + std::to_string(n) + " coordinate" +
                   (n == 1 ? "" : "s") + " (" + CoordinateList(*model, link_index) + ")",
               "write one " + field + " per coordinate");
  };
  if (map.Has("default")) {
    const yaml::Value value = map.Get("default");
    std::vector<yaml::Value> items = value.AsSequence();
    if (static_cast<int>(items.size()) != n) count_problem(value, "value");
    for (int k = 0; k < n; ++k) {
      const int dof = link.first_dof + k;
      model->mutable_dof(dof).default_value =
          items[k].AsDouble() * CoordinateScale(*model, dof, angle_scale);
    }
  }
  if (map.Has("limits")) {
    const yaml::Value value = map.Get("limits");
    std::vector<yaml::Value> items = value.AsSequence();
    if (static_cast<int>(items.size()) != n) count_problem(value, "[lower, upper] pair");
    for (int k = 0; k < n; ++k) {
      const int dof = link.first_dof + k;
      const yaml::Value& pair = items[k];
      if (!pair.node().IsSequence() || pair.node().size() != 2) {
        pair.Fail("limit " + std::to_string(k + 1) + " of link '" + link.name + "' (" +
                      model->dof(dof).name + ") must be a pair [lower, upper], not " +
                      pair.KindName(),
                  "write [lower, upper]; use -.inf or .inf for no bound");
      }
      std::vector<yaml::Value> bounds = pair.AsSequence();
      const double lower = bounds[0].AsDoubleOrInfinite();
      const double upper = bounds[1].AsDoubleOrInfinite();
      if (lower > upper) {
        pair.Fail("lower limit " + yaml::FormatDouble(lower) + " is above upper limit " +
                      yaml::FormatDouble(upper) + " for " + model->dof(dof).name,
                  "write [lower, upper] with lower <= upper");
      }
      const double scale = CoordinateScale(*model, dof, angle_scale);
      model->mutable_dof(dof).lower = lower * scale;
      model->mutable_dof(dof).upper = upper * scale;
    }
  }
  // A default outside the limits is a contradiction the solvers cannot honour.
  for (int k = 0; k < n; ++k) {
    const Dof& dof = model->dof(link.first_dof + k);
    if (dof.default_value < dof.lower || dof.default_value > dof.upper) {
      const yaml::Value where = map.Has("default") ? map.Get("default") : map.Get("limits");
      const double scale = CoordinateScale(*model, link.first_dof + k, angle_scale);
      where.Fail("the default of " + dof.name + " (" +
                     yaml::FormatDouble(dof.default_value / scale) + ") lies outside its limits [" +
                     yaml::FormatDouble(dof.lower / scale) + ", " +
                     yaml::FormatDouble(dof.upper / scale) + "]",
                 "move the default inside the limits or widen them");
    }
  }
}

Model ParseModel(const std::string& text, const std::string& source, std::vector<Marker>* decoys) {
  const yaml::Node document = yaml::LoadDocument(text, source);
  const yaml::Map top = yaml::DocumentValue(document, &source).AsMap(kModelKeys);
  yaml::CheckFormatHeader(top, "mc.model", kFormatMajor, "a subject model");

  Model model;
  if (top.Has("name")) model.name = top.Get("name").AsString();

  double angle_scale = kRadPerDeg;
  if (top.Has("angle_unit")) {
    const yaml::Value unit = top.Get("angle_unit");
    const std::string text_unit = unit.AsString();
    if (text_unit == "rad") {
      angle_scale = 1.0;
    } else if (text_unit != "deg") {
      unit.Fail("angle_unit '" + text_unit + "' is neither 'deg' nor 'rad'",
                "write 'angle_unit: deg' or 'angle_unit: rad'");
    }
  }

  const yaml::Value links_value =
      top.Required("links", "add a 'links:' list with at least the root link");
  const std::vector<yaml::Value> items = links_value.AsSequence();
  if (items.empty()) {
    links_value.Fail("the model has no links", "list at least the root link under 'links:'");
  }

  // First pass: names (unique) and parent names.
  std::vector<LinkEntry> entries;
  std::map<std::string, int> index_of;
  for (const yaml::Value& item : items) {
    const int number = static_cast<int>(entries.size()) + 1;
    const yaml::Value described(&item.source(), item.node(), item.mark(),
                                yaml::ItemName(item, "link", number));
    yaml::Map map = described.AsMap(kAllLinkKeys);
    const std::string name = map.Required("name").AsName();
    map.set_what("link '" + name + "'");
    if (auto it = index_of.find(name); it != index_of.end()) {
      map.Get("name").Fail("duplicate link name '" + name + "' (first defined at " +
                               LineOf(entries[it->second].map.self().mark()) + ")",
                           "give every link its own name");
    }
    std::optional<yaml::Value> parent;
    if (map.Has("parent")) {
      parent = map.Get("parent");
      parent->AsName();  // a scalar, non-empty
    }
    index_of[name] = static_cast<int>(entries.size());
    entries.push_back(LinkEntry{map, name, parent});
  }

  // Second pass: the tree, in file order (parents before children).
  int root = -1;
  for (int i = 0; i < static_cast<int>(entries.size()); ++i) {
    const LinkEntry& entry = entries[i];
    const yaml::Map& map = entry.map;
    Link link;
    link.name = entry.name;
    if (!entry.parent) {
      if (root >= 0) {
        map.self().Fail("second root: link '" + entry.name + "' has no parent, but link '" +
                            entries[root].name + "' (" + LineOf(entries[root].map.self().mark()) +
                            ") is already the root",
                        "give '" + entry.name + "' a 'parent'; a model has exactly one root");
      }
      root = i;
      link.parent = -1;
    } else {
      const yaml::Value& parent = *entry.parent;
      const std::string parent_name = parent.node().Scalar();
      auto it = index_of.find(parent_name);
      if (parent_name == entry.name) {
        parent.Fail("link '" + entry.name + "' is its own parent (a cycle)",
                    "name the link it is attached to");
      }
      if (it == index_of.end()) {
        std::vector<std::string> names;
        for (const LinkEntry& e : entries) names.push_back(e.name);
        const std::string nearest = yaml::NearestName(parent_name, names);
        parent.Fail("unknown parent link '" + parent_name + "' of link '" + entry.name + "'",
                    nearest.empty() ? "define a link named '" + parent_name + "' before '" +
                                          entry.name + "', or correct the name"
                                    : "did you mean '" + nearest + "'?");
      }
      const int j = it->second;
      if (j > i) {
        const std::vector<std::string> cycle = FindCycle(entries, index_of, i, j);
        if (!cycle.empty()) {
          parent.Fail("the parents of link '" + entry.name + "' form a cycle: " + JoinChain(cycle) +
                          " (each is the parent of the one before)",
                      "break the cycle: one of these links must hang from a link outside it");
        }
        parent.Fail("parent link '" + parent_name + "' of link '" + entry.name +
                        "' is defined after it (at " + LineOf(entries[j].map.self().mark()) + ")",
                    "move link '" + parent_name + "' above '" + entry.name +
                        "': parents come before their children");
      }
      link.parent = j;
    }

    const yaml::Value joint_value =
        map.Required("joint", "add 'joint: <type>' (" + std::string(kJointTypes) + ")");
    const std::string joint_text = joint_value.AsString();
    if (!ParseJointType(joint_text, &link.joint.type)) {
      joint_value.Fail("unknown joint type '" + joint_text + "' of link '" + entry.name + "'",
                       std::string("use one of ") + kJointTypes);
    }
    // Keys that exist but do not fit this joint type.
    const std::vector<std::string> allowed = LinkKeys(link.joint.type);
    for (const std::string& key : kAllLinkKeys) {
      if (map.Has(key) && std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        throw InputError(source, yaml::Place(map.KeyMark(key)),
                         "key '" + key + "' does not apply to the " + joint_text +
                             " joint of link '" + entry.name + "'",
                         "remove it; 'axis' is for hinge, slider and universal joints, 'axis2' "
                         "for universal ones, and a fixed joint has no 'default' or 'limits'");
      }
    }
    if (HasAxis(link.joint.type)) {
      link.joint.axis =
          ReadAxis(map.Required("axis", "add 'axis: [x, y, z]' for the " + joint_text + " joint"),
                   entry.name);
    }
    if (link.joint.type == JointType::kUniversal) {
      const yaml::Value axis2 =
          map.Required("axis2", "add 'axis2: [x, y, z]' (the second axis of the universal joint)");
      link.joint.axis2 = ReadAxis(axis2, entry.name);
      if (link.joint.axis.cross(link.joint.axis2).norm() < 1e-9) {
        axis2.Fail("axis2 of link '" + entry.name + "' is parallel to its axis",
                   "a universal joint needs two different axes");
      }
    }
    if (map.Has("coupled_before")) {
      link.joint.coupled_before = ReadCoupledAxes(map.Get("coupled_before"), entry.name);
    }
    if (map.Has("coupled_after")) {
      link.joint.coupled_after = ReadCoupledAxes(map.Get("coupled_after"), entry.name);
    }
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    if (map.Has("offset")) offset = map.Get("offset").AsVector3();
    Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
    if (map.Has("orientation")) {
      rotation = QuaternionFromRotationVector(map.Get("orientation").AsVector3() * angle_scale);
    }
    link.parent_from_joint = Rigid3d(rotation, offset);
    if (map.Has("capsule")) {
      const yaml::Map capsule = map.Get("capsule").AsMap(kCapsuleKeys);
      link.capsule.start = capsule.Required("start").AsVector3();
      link.capsule.end = capsule.Required("end").AsVector3();
      const yaml::Value radius = capsule.Required("radius");
      link.capsule.radius = radius.AsDouble();
      if (link.capsule.radius < 0) {
        radius.Fail(radius.what() + " is negative", "write a radius >= 0 (metres)");
      }
    }
    int index = -1;
    try {
      index = model.AddLink(link);
    } catch (const std::invalid_argument& e) {
      map.self().Fail(e.what(), "correct link '" + entry.name + "'");
    }
    ReadLinkDetails(entry, index, angle_scale, &model);
    if (map.Has("coordinates")) {
      // Names of the coordinates (OpenSim's), instead of "<link>.<rx>".
      const yaml::Value value = map.Get("coordinates");
      const std::vector<yaml::Value> names = value.AsSequence();
      const Link& added = model.link(index);
      if (static_cast<int>(names.size()) != added.num_dof) {
        value.Fail(value.what() + " has " + std::to_string(names.size()) + " names; the " +
                       joint_text + " joint has " + std::to_string(added.num_dof) + " coordinates",
                   "write one name per coordinate");
      }
      for (int k = 0; k < added.num_dof; ++k) {
        const std::string name = names[k].AsName();
        for (int d = 0; d < model.num_dof(); ++d) {
          if (model.dof(d).name == name) {
            names[k].Fail("coordinate name '" + name + "' is used twice",
                          "give every coordinate its own name");
          }
        }
        model.mutable_dof(added.first_dof + k).name = name;
      }
    }
  }

  if (top.Has("markers")) {
    for (Marker& marker : ReadMarkers(top.Get("markers"), model)) model.AddMarker(marker);
  }
  if (top.Has("decoys")) {
    std::vector<Marker> read = ReadMarkers(top.Get("decoys"), model);  // checked in any case
    if (decoys) *decoys = std::move(read);
  }
  return model;
}

// Runs a reader, converting any yaml-cpp exception (with its line) into an
// InputError: no input may crash or escape as a foreign exception.
template <typename F>
auto Guarded(const std::string& source, F&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const YAML::Exception& e) {
    yaml::ThrowFromYamlException(e, source);
  }
}

void AppendMarkers(const Model& model, std::string* out) {
  for (const Marker& marker : model.markers()) {
    *out += "  - {name: " + yaml::FormatString(marker.name) +
            ", link: " + yaml::FormatString(model.link(marker.link).name) +
            ", offset: " + yaml::FormatVector3(marker.marker_in_link);
    if (marker.weight != 1.0) *out += ", weight: " + yaml::FormatDouble(marker.weight);
    *out += "}\n";
  }
}

}  // namespace

Model ParseModelYaml(const std::string& text, const std::string& source_name) {
  return Guarded(source_name, [&] { return ParseModel(text, source_name, nullptr); });
}

Model ReadModelFile(const std::string& path) {
  return ParseModelYaml(yaml::ReadTextFile(path), path);
}

Model ReadModelFile(const std::string& path, std::vector<Marker>* decoys) {
  decoys->clear();
  const std::string text = yaml::ReadTextFile(path);
  return Guarded(path, [&] { return ParseModel(text, path, decoys); });
}

std::vector<Marker> ParseModelDecoys(const std::string& text, const std::string& source_name,
                                     const Model& model) {
  return Guarded(source_name, [&] {
    const yaml::Node document = yaml::LoadDocument(text, source_name);
    const yaml::Map top = yaml::DocumentValue(document, &source_name).AsMap(kModelKeys);
    return top.Has("decoys") ? ReadMarkers(top.Get("decoys"), model) : std::vector<Marker>{};
  });
}

std::vector<Marker> ReadModelDecoys(const std::string& path, const Model& model) {
  return ParseModelDecoys(yaml::ReadTextFile(path), path, model);
}

std::string DecoysToYaml(const Model& model, const std::vector<Marker>& decoys) {
  if (decoys.empty()) return "";
  std::string out = "decoys:\n";
  for (const Marker& decoy : decoys) {
    out += "  - {name: " + yaml::FormatString(decoy.name) +
           ", link: " + yaml::FormatString(model.link(decoy.link).name) +
           ", offset: " + yaml::FormatVector3(decoy.marker_in_link) + "}\n";
  }
  return out;
}

std::string ModelToYaml(const Model& model) {
  std::string out = "format: mc.model\nformat_version: 1\n";
  if (!model.name.empty()) out += "name: " + yaml::FormatString(model.name) + "\n";
  out += "angle_unit: deg\nlinks:\n";
  for (int i = 0; i < model.num_links(); ++i) {
    const Link& link = model.link(i);
    out += "  - name: " + yaml::FormatString(link.name) + "\n";
    if (link.parent >= 0) {
      out += "    parent: " + yaml::FormatString(model.link(link.parent).name) + "\n";
    }
    out += std::string("    joint: ") + ToString(link.joint.type) + "\n";
    if (HasAxis(link.joint.type)) out += "    axis: " + yaml::FormatVector3(link.joint.axis) + "\n";
    if (link.joint.type == JointType::kUniversal) {
      out += "    axis2: " + yaml::FormatVector3(link.joint.axis2) + "\n";
    }
    const Eigen::Vector3d& offset = link.parent_from_joint.translation;
    if (link.parent >= 0 || !offset.isZero(0)) {
      out += "    offset: " + yaml::FormatVector3(offset) + "\n";
    }
    const Eigen::Vector3d orientation =
        RotationVectorFromQuaternion(link.parent_from_joint.rotation);
    if (!orientation.isZero(0)) {
      out += "    orientation: " + yaml::FormatVector3(orientation * kDegPerRad) + "\n";
    }
    bool any_default = false;
    bool any_limit = false;
    for (int k = 0; k < link.num_dof; ++k) {
      const Dof& dof = model.dof(link.first_dof + k);
      any_default |= dof.default_value != 0;
      any_limit |= std::isfinite(dof.lower) || std::isfinite(dof.upper);
    }
    auto in_file_unit = [&](int k, double value) {
      return model.dof(link.first_dof + k).rotational ? value * kDegPerRad : value;
    };
    if (any_default) {
      std::vector<double> values;
      for (int k = 0; k < link.num_dof; ++k) {
        values.push_back(in_file_unit(k, model.dof(link.first_dof + k).default_value));
      }
      out += "    default: " + yaml::FormatDoubles(values.data(), link.num_dof) + "\n";
    }
    if (any_limit) {
      out += "    limits: [";
      for (int k = 0; k < link.num_dof; ++k) {
        const Dof& dof = model.dof(link.first_dof + k);
        const double pair[2] = {in_file_unit(k, dof.lower), in_file_unit(k, dof.upper)};
        out += (k > 0 ? ", " : "") + yaml::FormatDoubles(pair, 2);
      }
      out += "]\n";
    }
    bool renamed = false;
    for (int k = 0; k < link.num_dof; ++k) {
      renamed |= model.dof(link.first_dof + k).name !=
                 link.name + "." + DefaultCoordinateName(link.joint.type, k);
    }
    if (renamed) {
      out += "    coordinates: [";
      for (int k = 0; k < link.num_dof; ++k) {
        out += (k > 0 ? ", " : "") + yaml::FormatString(model.dof(link.first_dof + k).name);
      }
      out += "]\n";
    }
    if (!link.joint.coupled_before.empty()) {
      out += "    coupled_before:\n" + CoupledAxesToYaml(link.joint.coupled_before);
    }
    if (!link.joint.coupled_after.empty()) {
      out += "    coupled_after:\n" + CoupledAxesToYaml(link.joint.coupled_after);
    }
    const Capsule& capsule = link.capsule;
    if (capsule.radius != 0 || !capsule.start.isZero(0) || !capsule.end.isZero(0)) {
      out += "    capsule: {start: " + yaml::FormatVector3(capsule.start) +
             ", end: " + yaml::FormatVector3(capsule.end) +
             ", radius: " + yaml::FormatDouble(capsule.radius) + "}\n";
    }
  }
  if (model.num_markers() > 0) {
    out += "markers:\n";
    AppendMarkers(model, &out);
  }
  return out;
}

void WriteModelFile(const std::string& path, const Model& model) {
  yaml::WriteTextFileAtomically(path, ModelToYaml(model));
}

void ParseMarkerSetYaml(const std::string& text, const std::string& source_name, Model* model) {
  std::vector<Marker> markers = Guarded(source_name, [&] {
    const yaml::Node document = yaml::LoadDocument(text, source_name);
    const yaml::Map top = yaml::DocumentValue(document, &source_name).AsMap(kMarkerSetKeys);
    yaml::CheckFormatHeader(top, "mc.markerset", kFormatMajor, "a marker set");
    return ReadMarkers(top.Required("markers", "add a 'markers:' list"), *model);
  });
  model->ClearMarkers();
  for (Marker& marker : markers) model->AddMarker(std::move(marker));
}

void ReadMarkerSetFile(const std::string& path, Model* model) {
  ParseMarkerSetYaml(yaml::ReadTextFile(path), path, model);
}

std::string MarkerSetToYaml(const Model& model) {
  std::string out = "format: mc.markerset\nformat_version: 1\n";
  if (model.num_markers() == 0) return out + "markers: []\n";
  out += "markers:\n";
  AppendMarkers(model, &out);
  return out;
}

void WriteMarkerSetFile(const std::string& path, const Model& model) {
  yaml::WriteTextFileAtomically(path, MarkerSetToYaml(model));
}

}  // namespace mc
