#include "formats/opensim/osim_model.h"

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include "core/util/error.h"
#include "formats/opensim/xml_fields.h"
#include "formats/xml/simple_xml.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

using opensim::XmlReader;

constexpr double kPi = 3.14159265358979323846;
constexpr const char* kRemedy =
    "this element is not supported by the OpenSim reader (formats/opensim/README.md)";

// A frame of the model: the body it is fixed to ("ground" for the ground) and
// its pose in that body.
struct Frame {
  std::string body;
  Rigid3d body_from_frame;
};

// One axis of a joint, in application order.
struct JointAxis {
  bool rotation = false;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  int coordinate = -1;  // index into the joint's coordinates; -1: constant
  CoordinateFunction function;
  bool identity = false;  // value == the coordinate
  const XmlElement* element = nullptr;
};

struct JointCoordinate {
  std::string name;
  double default_value = 0;
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  const XmlElement* element = nullptr;
};

Eigen::Quaterniond BodyFixedXyz(const Eigen::Vector3d& angles) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angles.x(), Eigen::Vector3d::UnitX()) *
                            Eigen::AngleAxisd(angles.y(), Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(angles.z(), Eigen::Vector3d::UnitZ()))
      .normalized();
}

// The last component of a socket path ("/bodyset/pelvis" -> "pelvis").
std::string LastComponent(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

Rigid3d WorldFromGround() {
  return Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX())),
                 Eigen::Vector3d::Zero());
}

double OpenSimFrameTime(int64_t frame_index, double frame_rate_hz) {
  return static_cast<double>(frame_index - 1) / frame_rate_hz;
}

namespace {

class OsimReader {
 public:
  OsimReader(const std::string& source) : xml_(source) {}

  Model Read(const std::string& text) {
    const std::unique_ptr<XmlElement> root = ParseXml(text, xml_.source(), kRemedy);
    if (root->name != "OpenSimDocument") {
      xml_.Fail(*root, "is not an OpenSim document (the root must be <OpenSimDocument>)",
                "give an OpenSim .osim model file");
    }
    const std::string* version = root->Attribute("Version");
    if (version != nullptr && std::atoi(version->c_str()) < 40000) {
      xml_.Fail(
          *root,
          "is an OpenSim 3 model file (Version " + *version + "); only OpenSim 4 files are read",
          "open the model in OpenSim 4 and save it (that converts it), then use the new file");
    }
    const XmlElement& model_element = xml_.RequiredChild(*root, "Model");
    model_.name = XmlReader::Name(model_element);
    if (const XmlElement* units = model_element.Child("length_units")) {
      const std::string unit = xml_.Text(*units);
      if (unit != "meters" && unit != "m" && unit != "meter") {
        xml_.Fail(*units, "length unit '" + unit + "' is not supported",
                  "scale the model to meters in OpenSim");
      }
    }
    ReadBodies(model_element);
    ReadJoints(model_element);
    ReadConstraints(model_element);
    ReadMarkers(model_element);
    return std::move(model_);
  }

 private:
  // <BodySet><objects><Body name=...>.
  void ReadBodies(const XmlElement& model_element) {
    if (const XmlElement* set = model_element.Child("BodySet")) {
      if (const XmlElement* objects = set->Child("objects")) {
        for (const auto& body : objects->children) {
          if (body->name != "Body") {
            xml_.Fail(*body, "is not a <Body>", "only <Body> elements belong in the BodySet");
          }
          const std::string name = XmlReader::Name(*body);
          if (name.empty() || name == "ground" || !bodies_.insert(name).second) {
            xml_.Fail(*body, "needs a unique name (not 'ground')", "rename the body");
          }
          body_elements_[name] = body.get();
        }
      }
    }
  }

  // Resolves a socket path to a body frame, or to one of the joint's offset frames.
  Frame ResolveFrame(const XmlElement& socket, const std::map<std::string, Frame>& local) const {
    const std::string path = xml_.Text(socket);
    const std::string name = LastComponent(path);
    if (path.find('/') == std::string::npos || path.rfind("../", 0) == 0 ||
        path.find("/frames/") != std::string::npos) {
      if (auto it = local.find(name); it != local.end()) return it->second;
    }
    if (name == "ground" || bodies_.count(name) > 0) return Frame{name, Rigid3d()};
    if (auto it = local.find(name); it != local.end()) return it->second;
    xml_.Fail(socket,
              "names the frame '" + path +
                  "', which is neither a body, the ground nor "
                  "a PhysicalOffsetFrame of this joint",
              "point it at a body (/bodyset/<name>) or an offset frame in the joint's <frames>");
  }

  std::map<std::string, Frame> OffsetFrames(const XmlElement& joint) const {
    std::map<std::string, Frame> frames;
    const XmlElement* list = joint.Child("frames");
    if (list == nullptr) return frames;
    for (const auto& frame : list->children) {
      if (frame->name != "PhysicalOffsetFrame") {
        xml_.Fail(*frame, "is not a PhysicalOffsetFrame", kRemedy);
      }
      const Frame parent = ResolveFrame(xml_.RequiredChild(*frame, "socket_parent"), frames);
      Rigid3d offset;
      if (const XmlElement* t = frame->Child("translation")) offset.translation = xml_.Vector3(*t);
      if (const XmlElement* o = frame->Child("orientation")) {
        offset.rotation = BodyFixedXyz(xml_.Vector3(*o));
      }
      frames[XmlReader::Name(*frame)] = Frame{parent.body, parent.body_from_frame * offset};
    }
    return frames;
  }

  CoordinateFunction Function(const XmlElement& element, bool* identity) const {
    *identity = false;
    try {
      if (element.name == "LinearFunction") {
        const std::vector<double> c = xml_.Numbers(xml_.RequiredChild(element, "coefficients"));
        if (c.size() != 2) {
          xml_.Fail(element, "needs 2 coefficients (slope, intercept)", "write <coefficients> a b");
        }
        *identity = c[0] == 1 && c[1] == 0;
        return CoordinateFunction::Polynomial({c[1], c[0]});
      }
      if (element.name == "Constant") {
        return CoordinateFunction::Polynomial({xml_.Number(xml_.RequiredChild(element, "value"))});
      }
      if (element.name == "PolynomialFunction") {
        // OpenSim (SimTK::Function::Polynomial): highest power first.
        std::vector<double> c = xml_.Numbers(xml_.RequiredChild(element, "coefficients"));
        std::reverse(c.begin(), c.end());
        *identity = c.size() == 2 && c[0] == 0 && c[1] == 1;
        return CoordinateFunction::Polynomial(c);
      }
      if (element.name == "SimmSpline") {
        return CoordinateFunction::Spline(xml_.Numbers(xml_.RequiredChild(element, "x")),
                                          xml_.Numbers(xml_.RequiredChild(element, "y")));
      }
      if (element.name == "MultiplierFunction") {
        const XmlElement& wrapper = xml_.RequiredChild(element, "function");
        if (wrapper.children.size() != 1) {
          xml_.Fail(wrapper, "must hold exactly one function", "give the function to scale");
        }
        bool inner_identity = false;
        const CoordinateFunction inner = Function(*wrapper.children[0], &inner_identity);
        const double scale = element.Child("scale") ? xml_.Number(*element.Child("scale")) : 1.0;
        *identity = inner_identity && scale == 1.0;
        if (inner.kind() == CoordinateFunction::Kind::kSpline) {
          return CoordinateFunction::Spline(inner.knots_x(), inner.knots_y(),
                                            scale * inner.scale());
        }
        return CoordinateFunction::Polynomial(inner.coefficients(), scale * inner.scale());
      }
    } catch (const std::invalid_argument& e) {
      xml_.Fail(element, e.what(), "correct the function's values");
    }
    xml_.Fail(element, "is a function the OpenSim reader does not support",
              "use LinearFunction, Constant, PolynomialFunction, SimmSpline or a "
              "MultiplierFunction of one of them");
  }

  // The axes of a joint in application order, and its coordinates.
  void JointAxes(const XmlElement& joint, std::vector<JointCoordinate>* coordinates,
                 std::vector<JointAxis>* axes) const {
    if (const XmlElement* list = joint.Child("coordinates")) {
      for (const auto& c : list->children) {
        if (c->name != "Coordinate") xml_.Fail(*c, "is not a <Coordinate>", kRemedy);
        JointCoordinate coordinate;
        coordinate.name = XmlReader::Name(*c);
        coordinate.element = c.get();
        if (coordinate.name.empty()) xml_.Fail(*c, "has no name", "name the coordinate");
        if (const XmlElement* d = c->Child("default_value")) {
          coordinate.default_value = xml_.Number(*d);
        }
        const bool clamped = c->Child("clamped") && xml_.Bool(*c->Child("clamped"));
        const bool locked = c->Child("locked") && xml_.Bool(*c->Child("locked"));
        if (c->Child("prescribed") && xml_.Bool(*c->Child("prescribed"))) {
          xml_.Fail(*c, "is prescribed; prescribed coordinates are not supported",
                    "set <prescribed>false</prescribed>, or lock the coordinate");
        }
        if (clamped) {
          const std::vector<double> range = xml_.Numbers(xml_.RequiredChild(*c, "range"));
          if (range.size() != 2 || range[0] > range[1]) {
            xml_.Fail(*c->Child("range"), "must be two numbers, lower <= upper", "write lo hi");
          }
          coordinate.lower = range[0];
          coordinate.upper = range[1];
          coordinate.default_value = std::clamp(coordinate.default_value, range[0], range[1]);
        }
        if (locked) coordinate.lower = coordinate.upper = coordinate.default_value;
        coordinates->push_back(coordinate);
      }
    }
    auto coordinate_index = [&](const std::string& name, const XmlElement& where) {
      for (size_t i = 0; i < coordinates->size(); ++i) {
        if ((*coordinates)[i].name == name) return static_cast<int>(i);
      }
      xml_.Fail(where, "names coordinate '" + name + "', which is not one of this joint's",
                "coupling to another joint's coordinate is not supported");
    };
    // Predefined joints: their coordinates in order drive fixed axes.
    auto predefined = [&](const std::vector<std::pair<bool, Eigen::Vector3d>>& layout) {
      if (coordinates->size() != layout.size()) {
        xml_.Fail(joint,
                  "has " + std::to_string(coordinates->size()) + " coordinates, a " + joint.name +
                      " has " + std::to_string(layout.size()),
                  "list one <Coordinate> per degree of freedom");
      }
      for (size_t i = 0; i < layout.size(); ++i) {
        JointAxis axis;
        axis.rotation = layout[i].first;
        axis.axis = layout[i].second;
        axis.coordinate = static_cast<int>(i);
        axis.identity = true;
        axis.element = (*coordinates)[i].element;
        axes->push_back(axis);
      }
    };
    const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(),
                          z = Eigen::Vector3d::UnitZ();
    const std::string& type = joint.name;
    if (type == "WeldJoint") {
      predefined({});
    } else if (type == "PinJoint") {
      predefined({{true, z}});
    } else if (type == "SliderJoint") {
      predefined({{false, x}});
    } else if (type == "UniversalJoint") {
      predefined({{true, x}, {true, y}});
    } else if (type == "BallJoint" || type == "GimbalJoint") {
      predefined({{true, x}, {true, y}, {true, z}});
    } else if (type == "PlanarJoint") {
      // rz, tx, ty: translation in the parent frame, then the rotation.
      predefined({{true, z}, {false, x}, {false, y}});
      std::rotate(axes->begin(), axes->begin() + 1, axes->end());
    } else if (type == "FreeJoint") {
      // rx ry rz tx ty tz: translation in the parent frame, then body-fixed X-Y-Z.
      predefined({{true, x}, {true, y}, {true, z}, {false, x}, {false, y}, {false, z}});
      std::rotate(axes->begin(), axes->begin() + 3, axes->end());
    } else if (type == "CustomJoint") {
      const XmlElement& transform = xml_.RequiredChild(joint, "SpatialTransform");
      std::vector<JointAxis> rotations, translations;
      for (const auto& t : transform.children) {
        if (t->name != "TransformAxis") xml_.Fail(*t, "is not a <TransformAxis>", kRemedy);
        const std::string name = XmlReader::Name(*t);
        JointAxis axis;
        axis.element = t.get();
        axis.rotation = name.rfind("rotation", 0) == 0;
        if (!axis.rotation && name.rfind("translation", 0) != 0) {
          xml_.Fail(*t, "is neither rotation1-3 nor translation1-3", "name it as OpenSim does");
        }
        axis.axis = xml_.Vector3(xml_.RequiredChild(*t, "axis"));
        if (!(axis.axis.norm() > 1e-12)) xml_.Fail(*t, "has a zero axis", "give it a direction");
        axis.axis.normalize();
        const XmlElement* function = nullptr;
        for (const auto& child : t->children) {
          if (child->name == "coordinates" || child->name == "axis") continue;
          function = child->name == "function" && child->children.size() == 1
                         ? child->children[0].get()
                         : child.get();
        }
        std::vector<std::string> names;
        if (const XmlElement* c = t->Child("coordinates")) {
          std::istringstream in(c->text);
          for (std::string n; in >> n;) names.push_back(n);
        }
        if (names.size() > 1) {
          xml_.Fail(*t, "is driven by " + std::to_string(names.size()) + " coordinates",
                    "only axes driven by one coordinate are supported");
        }
        if (function == nullptr) {
          if (!names.empty()) xml_.Fail(*t, "has a coordinate but no function", "add a function");
          continue;  // an unused axis
        }
        axis.function = Function(*function, &axis.identity);
        if (!names.empty()) {
          axis.coordinate = coordinate_index(names[0], *t);
        } else {
          axis.identity = false;
          if (axis.function.kind() == CoordinateFunction::Kind::kSpline) {
            xml_.Fail(*t, "has a spline but no coordinate", "name the coordinate that drives it");
          }
        }
        (axis.rotation ? rotations : translations).push_back(axis);
      }
      // Simbody's FunctionBased mobilizer: X_FM = Translation(sum t_i a_i) * R1 R2 R3.
      axes->insert(axes->end(), translations.begin(), translations.end());
      axes->insert(axes->end(), rotations.begin(), rotations.end());
    } else {
      xml_.Fail(joint, "is a joint type the OpenSim reader does not support",
                "use CustomJoint, PinJoint, SliderJoint, UniversalJoint, BallJoint, "
                "GimbalJoint, PlanarJoint, FreeJoint or WeldJoint");
    }
  }

  // The constant value of an axis with no coordinate (0 for none).
  static double ConstantValue(const JointAxis& axis) { return axis.function.Value(0); }

  void AddJoint(const XmlElement& joint, const Frame& parent_frame, const Frame& child_frame) {
    const std::string joint_name = XmlReader::Name(joint);
    std::vector<JointCoordinate> coordinates;
    std::vector<JointAxis> axes;
    JointAxes(joint, &coordinates, &axes);
    // Each coordinate's own link is its first axis with the identity function.
    std::vector<int> home(coordinates.size(), -1);
    for (size_t a = 0; a < axes.size(); ++a) {
      const int c = axes[a].coordinate;
      if (c >= 0 && axes[a].identity && home[c] < 0) home[c] = static_cast<int>(a);
    }
    for (size_t c = 0; c < coordinates.size(); ++c) {
      if (home[c] < 0) {
        xml_.Fail(
            *coordinates[c].element,
            "drives no axis of joint '" + joint_name +
                "' one to one (a LinearFunction "
                "1 0); coordinates that only drive axes through other functions are not supported",
            "give the coordinate an axis it drives directly");
      }
    }
    // Links: one per home axis; the other axes attach to the home link of
    // their coordinate, before or after it, if only axes of that coordinate
    // (or constants) lie between.
    struct Pending {
      Link link;
      int coordinate = -1;
    };
    std::vector<Pending> chain;
    Rigid3d start_offset;  // constant axes ahead of every coordinate
    std::vector<const JointAxis*> between;
    auto flush_after = [&](int next_coordinate) {
      // `between` splits into the tail of the previous link and the head of the next.
      size_t split = 0;
      const int previous = chain.empty() ? -2 : chain.back().coordinate;
      while (split < between.size() &&
             (between[split]->coordinate == previous || between[split]->coordinate < 0)) {
        ++split;
      }
      for (size_t i = split; i < between.size(); ++i) {
        if (between[i]->coordinate >= 0 && between[i]->coordinate != next_coordinate) {
          xml_.Fail(*between[i]->element,
                    "is driven by coordinate '" + coordinates[between[i]->coordinate].name +
                        "' but lies between axes of other coordinates",
                    "such couplings are not supported; reorder the joint's axes");
        }
      }
      std::vector<CoupledAxis> tail, head;
      for (size_t i = 0; i < between.size(); ++i) {
        const JointAxis& a = *between[i];
        if (a.coordinate < 0 && ConstantValue(a) == 0) continue;  // no motion
        CoupledAxis coupled;
        coupled.rotation = a.rotation;
        coupled.axis = a.axis;
        coupled.function = a.function;
        if (i < split && !chain.empty()) {
          tail.push_back(coupled);
        } else if (i < split || next_coordinate < 0) {
          if (chain.empty()) {  // constants before every coordinate: a fixed offset
            const double v = ConstantValue(a);
            start_offset = start_offset *
                           (a.rotation ? Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(v, a.axis)),
                                                 Eigen::Vector3d::Zero())
                                       : Rigid3d(Eigen::Quaterniond::Identity(), v * a.axis));
          } else {
            tail.push_back(coupled);
          }
        } else {
          head.push_back(coupled);
        }
      }
      if (!chain.empty()) {
        auto& after = chain.back().link.joint.coupled_after;
        after.insert(after.end(), tail.begin(), tail.end());
      }
      between.clear();
      return head;
    };
    for (size_t a = 0; a < axes.size(); ++a) {
      const JointAxis& axis = axes[a];
      if (axis.coordinate >= 0 && home[axis.coordinate] == static_cast<int>(a)) {
        std::vector<CoupledAxis> head = flush_after(axis.coordinate);
        Pending pending;
        pending.coordinate = axis.coordinate;
        pending.link.name = joint_name + "." + coordinates[axis.coordinate].name;
        pending.link.joint.type = axis.rotation ? JointType::kHinge : JointType::kSlider;
        pending.link.joint.axis = axis.axis;
        pending.link.joint.coupled_before = std::move(head);
        chain.push_back(std::move(pending));
      } else {
        between.push_back(&axis);
      }
    }
    flush_after(-1);

    const bool child_offset = !child_frame.body_from_frame.translation.isZero(0) ||
                              child_frame.body_from_frame.rotation.vec() != Eigen::Vector3d::Zero();
    const int parent_link = LinkOfBody(parent_frame.body, joint);
    const Rigid3d parent_from_joint = (parent_link < 0 ? WorldFromGround() : Rigid3d()) *
                                      parent_frame.body_from_frame * start_offset;
    if (chain.empty()) {
      // A weld (or a joint of constants): one fixed link at the joint frame.
      Pending fixed;
      fixed.link.name = joint_name + ".child";
      fixed.link.joint.type = JointType::kFixed;
      chain.push_back(std::move(fixed));
    }
    // The chain's last link is the child frame: the body's own link unless
    // the body is offset from it (then a fixed link follows, below).
    if (!child_offset) chain.back().link.name = child_frame.body;
    int parent = parent_link;
    for (size_t i = 0; i < chain.size(); ++i) {
      Link link = std::move(chain[i].link);
      link.parent = parent;
      if (i == 0) link.parent_from_joint = parent_from_joint;
      int index = -1;
      try {
        index = model_.AddLink(std::move(link));
      } catch (const std::invalid_argument& e) {
        xml_.Fail(joint, e.what(), "rename the bodies so that every link name is unique");
      }
      if (chain[i].coordinate >= 0) {
        const JointCoordinate& c = coordinates[chain[i].coordinate];
        Dof& dof = model_.mutable_dof(model_.link(index).first_dof);
        for (const Dof& other : model_.dofs()) {
          if (&other != &dof && other.name == c.name) {
            xml_.Fail(*c.element, "is a second coordinate of that name", "rename it");
          }
        }
        dof.name = c.name;
        dof.default_value = c.default_value;
        dof.lower = c.lower;
        dof.upper = c.upper;
      }
      parent = index;
    }
    if (child_offset) {
      // The body's frame in the child frame: the inverse of its offset.
      Link body;
      body.name = child_frame.body;
      body.parent = parent;
      body.joint.type = JointType::kFixed;
      body.parent_from_joint = child_frame.body_from_frame.Inverse();
      try {
        parent = model_.AddLink(std::move(body));
      } catch (const std::invalid_argument& e) {
        xml_.Fail(joint, e.what(), "rename the bodies so that every link name is unique");
      }
    }
    body_link_[child_frame.body] = parent;
  }

  // The link of a body (the world for the ground: -1, unless a ground link exists).
  int LinkOfBody(const std::string& body, const XmlElement& where) const {
    if (auto it = body_link_.find(body); it != body_link_.end()) return it->second;
    if (body == "ground") return -1;
    xml_.Fail(where, "hangs from body '" + body + "', which no joint has placed yet", kRemedy);
  }

  void ReadJoints(const XmlElement& model_element) {
    struct Entry {
      const XmlElement* element;
      Frame parent, child;
    };
    std::vector<Entry> entries;
    const XmlElement* set = model_element.Child("JointSet");
    if (set != nullptr && set->Child("objects") != nullptr) {
      for (const auto& joint : set->Child("objects")->children) {
        const std::map<std::string, Frame> frames = OffsetFrames(*joint);
        Entry entry{joint.get(),
                    ResolveFrame(xml_.RequiredChild(*joint, "socket_parent_frame"), frames),
                    ResolveFrame(xml_.RequiredChild(*joint, "socket_child_frame"), frames)};
        if (entry.child.body == "ground") {
          xml_.Fail(*joint, "has the ground as its child", "swap parent and child frames");
        }
        entries.push_back(entry);
      }
    }
    std::map<std::string, const XmlElement*> child_of;
    int ground_children = 0;
    for (const Entry& entry : entries) {
      if (!child_of.emplace(entry.child.body, entry.element).second) {
        xml_.Fail(
            *entry.element,
            "is the second joint whose child is body '" + entry.child.body + "' (a closed loop)",
            "closed kinematic loops are not supported");
      }
      ground_children += entry.parent.body == "ground";
    }
    for (const std::string& body : bodies_) {
      if (child_of.count(body) == 0) {
        xml_.Fail(*body_elements_.at(body), "is attached to nothing (no joint has it as child)",
                  "add a joint (a WeldJoint to fix it)");
      }
    }
    if (ground_children != 1) {
      // Several chains from the ground: the ground becomes a fixed root link.
      Link ground;
      ground.name = "ground";
      ground.joint.type = JointType::kFixed;
      ground.parent_from_joint = WorldFromGround();
      body_link_["ground"] = model_.AddLink(ground);
    }
    // Parents before children.
    std::vector<char> done(entries.size(), 0);
    for (size_t added = 0; added < entries.size();) {
      bool progress = false;
      for (size_t i = 0; i < entries.size(); ++i) {
        if (done[i]) continue;
        const std::string& parent = entries[i].parent.body;
        if (parent != "ground" && body_link_.count(parent) == 0) continue;
        AddJoint(*entries[i].element, entries[i].parent, entries[i].child);
        done[i] = 1;
        ++added;
        progress = true;
      }
      if (!progress) {
        for (size_t i = 0; i < entries.size(); ++i) {
          if (!done[i]) {
            xml_.Fail(*entries[i].element,
                      "is part of a chain of joints not connected to the ground",
                      "connect the chain to the ground");
          }
        }
      }
    }
  }

  void ReadConstraints(const XmlElement& model_element) {
    const XmlElement* set = model_element.Child("ConstraintSet");
    if (set == nullptr || set->Child("objects") == nullptr) return;
    for (const auto& constraint : set->Child("objects")->children) {
      const XmlElement* enforced = constraint->Child("isEnforced");
      if (enforced != nullptr && !xml_.Bool(*enforced)) continue;
      xml_.Fail(*constraint, "is an enforced constraint; constraints are not supported",
                "couple the coordinates through a CustomJoint's axis functions, or set "
                "<isEnforced>false</isEnforced> to drop it knowingly");
    }
  }

  void ReadMarkers(const XmlElement& model_element) {
    const XmlElement* set = model_element.Child("MarkerSet");
    if (set == nullptr || set->Child("objects") == nullptr) return;
    for (const auto& element : set->Child("objects")->children) {
      if (element->name != "Marker") xml_.Fail(*element, "is not a <Marker>", kRemedy);
      Marker marker;
      marker.name = XmlReader::Name(*element);
      const XmlElement* socket = element->Child("socket_parent_frame");
      if (socket == nullptr) socket = element->Child("body");
      if (socket == nullptr) {
        xml_.Fail(*element, "names no body (socket_parent_frame)", "add <socket_parent_frame>");
      }
      const std::string body = LastComponent(xml_.Text(*socket));
      auto it = body_link_.find(body);
      if (it == body_link_.end()) {
        xml_.Fail(*socket, "names '" + xml_.Text(*socket) + "', which is not a body",
                  "attach the marker to a body (/bodyset/<name>)");
      }
      marker.link = it->second;
      if (const XmlElement* location = element->Child("location")) {
        marker.marker_in_link = xml_.Vector3(*location);
      }
      try {
        model_.AddMarker(marker);
      } catch (const std::invalid_argument& e) {
        xml_.Fail(*element, e.what(), "give every marker its own name");
      }
    }
  }

  XmlReader xml_;
  Model model_;
  std::set<std::string> bodies_;
  std::map<std::string, const XmlElement*> body_elements_;
  std::map<std::string, int> body_link_;
};

}  // namespace

Model ParseOsimModel(const std::string& text, const std::string& source_name) {
  return OsimReader(source_name).Read(text);
}

Model ReadOsimModel(const std::string& path) {
  return ParseOsimModel(yaml::ReadTextFile(path), path);
}

bool IsOsimPath(const std::string& path) {
  return path.size() >= 5 && path.compare(path.size() - 5, 5, ".osim") == 0;
}

}  // namespace mc
