#include "core/kinematics/model.h"

#include <cmath>
#include <stdexcept>

namespace mc {
namespace {

// Coordinate names per joint type, appended to "<link>.".
const char* const* CoordinateNames(JointType type) {
  static const char* const kFree[] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  static const char* const kBall[] = {"rx", "ry", "rz"};
  static const char* const kUniversal[] = {"a1", "a2"};
  static const char* const kHinge[] = {"angle"};
  static const char* const kSlider[] = {"d"};
  switch (type) {
    case JointType::kFree:
      return kFree;
    case JointType::kBall:
      return kBall;
    case JointType::kUniversal:
      return kUniversal;
    case JointType::kHinge:
      return kHinge;
    case JointType::kSlider:
      return kSlider;
    case JointType::kFixed:
      return nullptr;
  }
  return nullptr;
}

bool IsRotationalCoordinate(JointType type, int i) {
  switch (type) {
    case JointType::kFree:
      return i >= 3;
    case JointType::kSlider:
      return false;
    default:
      return true;
  }
}

}  // namespace

const char* DefaultCoordinateName(JointType type, int k) {
  const char* const* names = CoordinateNames(type);
  return names != nullptr && k >= 0 && k < JointDofCount(type) ? names[k] : "";
}

int JointDofCount(JointType type) {
  switch (type) {
    case JointType::kFree:
      return 6;
    case JointType::kBall:
      return 3;
    case JointType::kUniversal:
      return 2;
    case JointType::kHinge:
    case JointType::kSlider:
      return 1;
    case JointType::kFixed:
      return 0;
  }
  return 0;
}

const char* ToString(JointType type) {
  switch (type) {
    case JointType::kFree:
      return "free";
    case JointType::kBall:
      return "ball";
    case JointType::kUniversal:
      return "universal";
    case JointType::kHinge:
      return "hinge";
    case JointType::kSlider:
      return "slider";
    case JointType::kFixed:
      return "fixed";
  }
  return "?";
}

bool ParseJointType(const std::string& text, JointType* type) {
  for (JointType t : {JointType::kFree, JointType::kBall, JointType::kUniversal, JointType::kHinge,
                      JointType::kSlider, JointType::kFixed}) {
    if (text == ToString(t)) {
      *type = t;
      return true;
    }
  }
  return false;
}

int Model::AddLink(Link link) {
  const int index = num_links();
  if (link.name.empty()) throw std::invalid_argument("a link has no name");
  if (FindLink(link.name) >= 0) {
    throw std::invalid_argument("duplicate link name '" + link.name + "'");
  }
  if (index == 0 && link.parent != -1) {
    throw std::invalid_argument("the first link '" + link.name + "' must be the root (no parent)");
  }
  if (index > 0 && (link.parent < 0 || link.parent >= index)) {
    throw std::invalid_argument("link '" + link.name +
                                "' must have a parent that was added before it (only one root)");
  }
  if (link.joint.coupled()) {
    if (link.joint.type != JointType::kHinge && link.joint.type != JointType::kSlider) {
      throw std::invalid_argument("link '" + link.name +
                                  "': only hinge and slider joints can have coupled axes");
    }
    for (const auto* list : {&link.joint.coupled_before, &link.joint.coupled_after}) {
      for (const CoupledAxis& coupled : *list) {
        if (!(std::abs(coupled.axis.norm() - 1) < 1e-9)) {
          throw std::invalid_argument("link '" + link.name +
                                      "': a coupled axis is not a unit vector");
        }
      }
    }
  }
  link.first_dof = num_dof();
  link.num_dof = JointDofCount(link.joint.type);
  const char* const* names = CoordinateNames(link.joint.type);
  for (int i = 0; i < link.num_dof; ++i) {
    Dof dof;
    dof.name = link.name + "." + names[i];
    dof.link = index;
    dof.rotational = IsRotationalCoordinate(link.joint.type, i);
    dofs_.push_back(dof);
  }
  std::vector<int> support = link.parent >= 0 ? support_[link.parent] : std::vector<int>{};
  for (int i = 0; i < link.num_dof; ++i) support.push_back(link.first_dof + i);
  support_.push_back(std::move(support));
  children_.emplace_back();
  if (link.parent >= 0) children_[link.parent].push_back(index);
  links_.push_back(std::move(link));
  return index;
}

int Model::AddMarker(Marker marker) {
  if (marker.name.empty()) throw std::invalid_argument("a marker has no name");
  if (FindMarker(marker.name) >= 0) {
    throw std::invalid_argument("duplicate marker name '" + marker.name + "'");
  }
  if (marker.link < 0 || marker.link >= num_links()) {
    throw std::invalid_argument("marker '" + marker.name + "' is on a link that does not exist");
  }
  if (!(marker.weight >= 0)) {
    throw std::invalid_argument("marker '" + marker.name + "' has a negative or NaN weight");
  }
  markers_.push_back(std::move(marker));
  return num_markers() - 1;
}

void Model::ClearMarkers() { markers_.clear(); }

int Model::FindLink(const std::string& link_name) const {
  for (int i = 0; i < num_links(); ++i) {
    if (links_[i].name == link_name) return i;
  }
  return -1;
}

int Model::FindMarker(const std::string& marker_name) const {
  for (int i = 0; i < num_markers(); ++i) {
    if (markers_[i].name == marker_name) return i;
  }
  return -1;
}

Eigen::VectorXd Model::DefaultPose() const {
  Eigen::VectorXd q(num_dof());
  for (int i = 0; i < num_dof(); ++i) q[i] = dofs_[i].default_value;
  return q;
}

Eigen::VectorXd Model::LowerLimits() const {
  Eigen::VectorXd q(num_dof());
  for (int i = 0; i < num_dof(); ++i) q[i] = dofs_[i].lower;
  return q;
}

Eigen::VectorXd Model::UpperLimits() const {
  Eigen::VectorXd q(num_dof());
  for (int i = 0; i < num_dof(); ++i) q[i] = dofs_[i].upper;
  return q;
}

}  // namespace mc
