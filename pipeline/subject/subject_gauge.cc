#include "pipeline/subject/subject_gauge.h"

#include <Eigen/Geometry>

namespace mc {
namespace {

constexpr double kParallel = 1e-6;  // |a x b| below this (unit vectors): parallel

using Axes = Eigen::Matrix<double, 3, Eigen::Dynamic>;

// span(axes) intersected with the line along `direction` (unit).
Axes IntersectWithLine(const Axes& axes, const Eigen::Vector3d& direction) {
  if (axes.cols() == 0) return axes;
  const Eigen::Vector3d projected = axes * (axes.transpose() * direction);
  if ((projected - direction).norm() > kParallel) return Axes(3, 0);
  return direction;
}

// Axes of a post-multiplied turn the joint absorbs (link frame).
Axes OwnJointAxes(const Link& link) {
  switch (link.joint.type) {
    case JointType::kFree:
    case JointType::kBall:
      return Eigen::Matrix3d::Identity();
    case JointType::kHinge:
      return link.joint.axis.normalized();
    case JointType::kUniversal:
      return link.joint.axis2.normalized();
    default:
      return Axes(3, 0);
  }
}

}  // namespace

std::vector<LinkGauge> UnobservableLinkRotations(const Model& model) {
  const int n = model.num_links();
  std::vector<char> has_markers(n, 0);  // in the link's subtree
  for (const Marker& marker : model.markers()) has_markers[marker.link] = 1;
  for (int l = n - 1; l > 0; --l) {
    if (has_markers[l]) has_markers[model.link(l).parent] = 1;
  }
  std::vector<LinkGauge> gauges(n);
  for (int l = 0; l < n; ++l) {
    const Link& link = model.link(l);
    if (link.joint.type == JointType::kFixed && link.parent >= 0) {
      const LinkGauge& parent = gauges[link.parent];
      gauges[l].frame_link = parent.frame_link;
      gauges[l].frame_from_link = parent.frame_from_link * link.parent_from_joint;
      gauges[l].axes = parent.axes;
      continue;
    }
    LinkGauge& gauge = gauges[l];
    gauge.frame_link = l;
    Axes axes = OwnJointAxes(link);
    // The rigid body of l: l and its fixed descendants.
    std::vector<std::pair<int, Rigid3d>> body = {{l, Rigid3d()}};
    for (size_t b = 0; b < body.size() && axes.cols() > 0; ++b) {
      for (int child : model.Children(body[b].first)) {
        const Link& c = model.link(child);
        const Rigid3d frame_from_joint = body[b].second * c.parent_from_joint;
        if (c.joint.type == JointType::kFixed) {
          body.emplace_back(child, frame_from_joint);
          continue;
        }
        if (!has_markers[child]) continue;
        const Eigen::Vector3d centre = frame_from_joint.translation;
        if (centre.norm() > 1e-9) axes = IntersectWithLine(axes, centre.normalized());
        const Eigen::Matrix3d rotation = frame_from_joint.rotation.toRotationMatrix();
        switch (c.joint.type) {
          case JointType::kFree:
          case JointType::kBall:
            break;
          case JointType::kHinge:
            axes = IntersectWithLine(axes, (rotation * c.joint.axis).normalized());
            break;
          case JointType::kUniversal:
            axes = IntersectWithLine(axes, (rotation * c.joint.axis).normalized());
            break;
          default:
            axes = Axes(3, 0);
        }
      }
    }
    gauge.axes = axes;
  }
  return gauges;
}

}  // namespace mc
