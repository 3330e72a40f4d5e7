#pragma once

// Models built in code for the kinematics and IK tests.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>

#include "core/kinematics/model.h"

namespace mc::test {

// A link with a joint of `type` at `offset` in its parent (axis for hinges,
// sliders and a universal joint's first axis).
inline Link MakeLink(const std::string& name, int parent, JointType type,
                     const Eigen::Vector3d& offset = Eigen::Vector3d::Zero(),
                     const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ()) {
  Link link;
  link.name = name;
  link.parent = parent;
  link.joint.type = type;
  link.joint.axis = axis;
  link.parent_from_joint.translation = offset;
  return link;
}

inline Eigen::Vector3d RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  Eigen::Vector3d v(normal(rng), normal(rng), normal(rng));
  return v.normalized();
}

inline Eigen::Quaterniond RandomRotation(std::mt19937& rng, double max_angle) {
  std::uniform_real_distribution<double> angle(-max_angle, max_angle);
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle(rng), RandomUnit(rng)));
}

// A random tree: a free root, then `num_links - 1` links whose joints cycle
// through ball, universal, hinge, slider and fixed in a shuffled order. Most
// links hang from the previous one (deep chains), some branch off earlier
// links. Joint frames are rotated, offsets 5-30 cm. `markers_per_link`
// markers per link, 5-15 cm from its origin.
inline Model RandomTreeModel(std::mt19937& rng, int num_links, int markers_per_link) {
  std::uniform_real_distribution<double> uniform(0, 1);
  Model model;
  model.name = "random_tree";
  Link root;
  root.name = "root";
  root.joint.type = JointType::kFree;
  model.AddLink(root);
  const JointType kTypes[] = {JointType::kBall, JointType::kUniversal, JointType::kHinge,
                              JointType::kSlider, JointType::kFixed};
  for (int i = 1; i < num_links; ++i) {
    Link link;
    link.name = "link" + std::to_string(i);
    link.parent = uniform(rng) < 0.75 ? i - 1 : static_cast<int>(uniform(rng) * i);
    link.joint.type = kTypes[(i + static_cast<int>(uniform(rng) * 2)) % 5];
    link.joint.axis = RandomUnit(rng);
    link.joint.axis2 = RandomUnit(rng);
    link.parent_from_joint =
        Rigid3d(RandomRotation(rng, 1.5), RandomUnit(rng) * (0.05 + 0.25 * uniform(rng)));
    model.AddLink(link);
  }
  for (int l = 0; l < num_links; ++l) {
    for (int k = 0; k < markers_per_link; ++k) {
      Marker marker;
      marker.name = "m" + std::to_string(l) + "_" + std::to_string(k);
      marker.link = l;
      marker.marker_in_link = RandomUnit(rng) * (0.05 + 0.1 * uniform(rng));
      marker.weight = 0.5 + uniform(rng);
      model.AddMarker(marker);
    }
  }
  return model;
}

// A random pose: root within 1 m of the origin, rotation vectors up to 2.5 rad,
// joint angles within +-1.5 rad, slider travel within +-0.2 m.
inline Eigen::VectorXd RandomPose(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> uniform(-1, 1);
  Eigen::VectorXd q(model.num_dof());
  for (const Link& link : model.links()) {
    const int d = link.first_dof;
    switch (link.joint.type) {
      case JointType::kFree:
        for (int k = 0; k < 3; ++k) q[d + k] = uniform(rng);
        q.segment<3>(d + 3) = RandomUnit(rng) * 2.5 * std::abs(uniform(rng));
        break;
      case JointType::kBall:
        q.segment<3>(d) = RandomUnit(rng) * 2.5 * std::abs(uniform(rng));
        break;
      case JointType::kUniversal:
        q[d] = 1.5 * uniform(rng);
        q[d + 1] = 1.5 * uniform(rng);
        break;
      case JointType::kHinge:
        q[d] = 1.5 * uniform(rng);
        break;
      case JointType::kSlider:
        q[d] = 0.2 * uniform(rng);
        break;
      case JointType::kFixed:
        break;
    }
  }
  return q;
}

// A human-like tree of 41 DOF: free pelvis, spine and chest balls, neck ball;
// per side a shoulder ball, elbow hinge, wrist universal, hip ball, knee
// hinge, ankle universal and toe hinge. Joint frames stay aligned with the
// parent (BVH-like offsets), y up. `markers_per_link` markers on every link but
// the toes (4-12 cm from the origin in random directions): every DOF but the
// two toe hinges is observable.
inline Model HumanLikeModel(std::mt19937& rng, int markers_per_link) {
  Model model;
  model.name = "human41";
  auto add = [&](const std::string& name, const std::string& parent, JointType type,
                 const Eigen::Vector3d& offset,
                 const Eigen::Vector3d& axis = Eigen::Vector3d::UnitX(),
                 const Eigen::Vector3d& axis2 = Eigen::Vector3d::UnitZ()) {
    Link link;
    link.name = name;
    link.parent = parent.empty() ? -1 : model.FindLink(parent);
    link.joint.type = type;
    link.joint.axis = axis;
    link.joint.axis2 = axis2;
    link.parent_from_joint.translation = offset;
    return model.AddLink(link);
  };
  using V = Eigen::Vector3d;
  add("pelvis", "", JointType::kFree, V(0, 0.95, 0));
  add("spine", "pelvis", JointType::kBall, V(0, 0.15, 0));
  add("chest", "spine", JointType::kBall, V(0, 0.25, 0));
  add("neck", "chest", JointType::kBall, V(0, 0.25, 0));
  for (const char* side : {"l", "r"}) {
    const double s = std::string(side) == "l" ? 1 : -1;
    const std::string p = std::string("_") + side;
    add("shoulder" + p, "chest", JointType::kBall, V(s * 0.2, 0.15, 0));
    add("elbow" + p, "shoulder" + p, JointType::kHinge, V(s * 0.3, 0, 0), V::UnitY());
    add("wrist" + p, "elbow" + p, JointType::kUniversal, V(s * 0.25, 0, 0), V::UnitZ(), V::UnitY());
    add("hip" + p, "pelvis", JointType::kBall, V(s * 0.1, -0.05, 0));
    add("knee" + p, "hip" + p, JointType::kHinge, V(0, -0.42, 0));
    add("ankle" + p, "knee" + p, JointType::kUniversal, V(0, -0.4, 0), V::UnitX(), V::UnitZ());
    add("toe" + p, "ankle" + p, JointType::kHinge, V(0, -0.05, 0.12));
  }
  std::uniform_real_distribution<double> uniform(0, 1);
  for (int l = 0; l < model.num_links(); ++l) {
    if (model.link(l).name.rfind("toe", 0) == 0) continue;
    for (int k = 0; k < markers_per_link; ++k) {
      Marker marker;
      marker.name = model.link(l).name + "_m" + std::to_string(k);
      marker.link = l;
      marker.marker_in_link = RandomUnit(rng) * (0.04 + 0.08 * uniform(rng));
      model.AddMarker(marker);
    }
  }
  return model;
}

}  // namespace mc::test
