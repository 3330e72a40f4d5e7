#include "tools/mc-synth/retarget.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/geometry/rotation.h"
#include "core/kinematics/kinematics.h"
#include "core/util/error.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

const std::vector<std::string> kTopKeys = {"format",    "format_version", "left_hip",
                                           "right_hip", "foot",           "links"};
const std::vector<std::string> kLinkKeys = {"link", "source", "aim", "source_aim"};

std::vector<std::string> LinkNames(const Model& model) {
  std::vector<std::string> names;
  for (const Link& l : model.links()) names.push_back(l.name);
  return names;
}

int RequireLink(const Model& model, const std::string& name, const std::string& path,
                const std::string& place, const std::string& role) {
  const int link = model.FindLink(name);
  if (link >= 0) return link;
  const std::string near = yaml::NearestName(name, LinkNames(model));
  throw InputError(path, place,
                   role + " '" + name + "' is not a link of model '" + model.name + "'",
                   near.empty() ? "name a link of that skeleton" : "did you mean '" + near + "'?");
}

// The child whose joint the segment of `link` runs to: `aim`, or the only child.
int AimChild(const Model& model, int link, const std::string& aim, const std::string& path,
             const std::string& place) {
  if (!aim.empty()) {
    const int child = RequireLink(model, aim, path, place, "aim");
    if (model.link(child).parent != link) {
      throw InputError(path, place,
                       "aim '" + aim + "' is not a child of '" + model.link(link).name + "'",
                       "aim at a child link of the mapped link");
    }
    return child;
  }
  return model.Children(link).size() == 1 ? model.Children(link)[0] : -1;
}

// The shortest rotation taking direction a onto direction b.
Eigen::Matrix3d ShortestRotation(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
}

// The hinge angle about `axis` nearest in rotation to R (its twist), the one
// of the 2 pi family nearest `previous`.
double HingeAngle(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& axis, double previous) {
  const Eigen::Quaterniond q(rotation);
  double angle = 2 * std::atan2(q.vec().dot(axis), q.w());
  angle += 2 * M_PI * std::round((previous - angle) / (2 * M_PI));
  return angle;
}

// The coordinates of a rotational joint (universal, or any with 1-3 angles)
// whose rotation is nearest `rotation`: Gauss-Newton on the rotation vector of
// the difference, from the previous frame's values.
void NearestJointAngles(const Link& link, const Eigen::Matrix3d& rotation, double* angles) {
  const int n = link.num_dof;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const Eigen::Vector3d r =
        LogSO3(JointTransform(link, angles).RotationMatrix().transpose() * rotation);
    Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian(3, n);
    for (int k = 0; k < n; ++k) {
      double shifted[6];
      std::copy(angles, angles + n, shifted);
      shifted[k] += 1e-6;
      jacobian.col(k) =
          (LogSO3(JointTransform(link, shifted).RotationMatrix().transpose() * rotation) - r) /
          1e-6;
    }
    const Eigen::MatrixXd normal =
        jacobian.transpose() * jacobian + 1e-9 * Eigen::MatrixXd::Identity(n, n);
    const Eigen::VectorXd step = -normal.ldlt().solve(jacobian.transpose() * r);
    for (int k = 0; k < n; ++k) angles[k] += step[k];
    if (step.norm() < 1e-10) break;
  }
}

struct BoundLink {
  int target = -1, source = -1;
  Eigen::Matrix3d offset;  // target world rotation = facing * source world rotation * offset
};

}  // namespace

RetargetMap ReadRetargetFile(const std::string& path) {
  const std::string text = yaml::ReadTextFile(path);
  RetargetMap map;
  map.path = path;
  try {
    const yaml::Node document = yaml::LoadDocument(text, path);
    const yaml::Map top = yaml::DocumentValue(document, &path).AsMap(kTopKeys);
    yaml::CheckFormatHeader(top, "mc.retarget", 1, "a retargeting map");
    map.left_hip = top.Required("left_hip", "name the target's left hip link").AsName();
    map.right_hip = top.Required("right_hip", "name the target's right hip link").AsName();
    map.foot = top.Required("foot", "name the target link whose height sets the scale").AsName();
    for (const yaml::Value& item : top.Required("links", "add a 'links:' list").AsSequence()) {
      const yaml::Map entry = item.AsMap(kLinkKeys);
      RetargetMap::LinkMapping mapping;
      mapping.link = entry.Required("link").AsName();
      mapping.source = entry.Required("source").AsName();
      if (entry.Has("aim")) mapping.aim = entry.Get("aim").AsName();
      if (entry.Has("source_aim")) mapping.source_aim = entry.Get("source_aim").AsName();
      mapping.place = item.place();
      for (const auto& other : map.links) {
        if (other.link == mapping.link) {
          item.Fail("link '" + mapping.link + "' is mapped twice (first at " + other.place + ")",
                    "map each target link once");
        }
      }
      map.links.push_back(std::move(mapping));
    }
  } catch (const YAML::Exception& e) {
    yaml::ThrowFromYamlException(e, path);
  }
  return map;
}

Eigen::MatrixXd RetargetMotion(const Model& source, const Eigen::MatrixXd& source_motion,
                               const Model& target, const RetargetMap& map,
                               RetargetSummary* summary) {
  MC_CHECK(source_motion.cols() == source.num_dof())
      << "the motion has " << source_motion.cols() << " columns, the source " << source.num_dof();
  RetargetSummary local_summary;
  RetargetSummary& out = summary ? *summary : local_summary;
  out = RetargetSummary();
  const Link& root = target.link(0);
  if (root.joint.type != JointType::kFree) {
    throw InputError(map.path, "", "the root of model '" + target.name + "' is not a free joint",
                     "retarget onto a model whose root moves freely (human41, human115)");
  }
  // Rest poses: the models' default coordinates.
  KinematicsData source_data(source), target_data(target);
  ForwardKinematics(source, source.DefaultPose(), &source_data);
  ForwardKinematics(target, target.DefaultPose(), &target_data);
  auto source_of = [&](const std::string& target_link, const std::string& role) {
    for (const auto& m : map.links) {
      if (m.link == target_link) return RequireLink(source, m.source, map.path, m.place, "source");
    }
    throw InputError(map.path, role, "'" + target_link + "' is not among the mapped links",
                     "map it in 'links' or name a mapped link");
  };
  const int left = RequireLink(target, map.left_hip, map.path, "left_hip", "left_hip");
  const int right = RequireLink(target, map.right_hip, map.path, "right_hip", "right_hip");
  const int foot = RequireLink(target, map.foot, map.path, "foot", "foot");
  const int source_left = source_of(map.left_hip, "left_hip");
  const int source_right = source_of(map.right_hip, "right_hip");
  const int source_foot = source_of(map.foot, "foot");
  const int source_root = source_of(root.name, "links");

  // Facing: turn the source about z so that its hips' left-right line is the target's.
  auto horizontal = [](Eigen::Vector3d v) {
    v.z() = 0;
    return v.normalized();
  };
  const Eigen::Vector3d target_left_dir =
      horizontal(target_data.link_origin_in_world[left] - target_data.link_origin_in_world[right]);
  const Eigen::Vector3d source_left_dir =
      horizontal(source_data.link_origin_in_world[source_left] -
                 source_data.link_origin_in_world[source_right]);
  const Eigen::Matrix3d facing = ShortestRotation(source_left_dir, target_left_dir);
  const double target_height =
      target_data.link_origin_in_world[0].z() - target_data.link_origin_in_world[foot].z();
  const double source_height = source_data.link_origin_in_world[source_root].z() -
                               source_data.link_origin_in_world[source_foot].z();
  if (!(target_height > 0 && source_height > 0)) {
    throw InputError(map.path, "foot",
                     "the foot link is not below the root in the rest pose of both skeletons",
                     "name a foot or ankle link");
  }
  out.scale = target_height / source_height;

  // Per mapped link the constant offset O (see retarget.h).
  std::vector<BoundLink> bound(target.num_links());
  std::vector<Eigen::Matrix3d> correction(target.num_links(), Eigen::Matrix3d::Identity());
  std::vector<char> mapped(target.num_links(), 0);
  for (const auto& m : map.links) {
    const int link = target.FindLink(m.link);
    if (link < 0) {
      out.skipped.push_back(m.link);
      continue;
    }
    mapped[link] = 1;
    bound[link].target = link;
    bound[link].source = RequireLink(source, m.source, map.path, m.place, "source");
  }
  for (int l = 0; l < target.num_links(); ++l) {  // parents first
    const int parent = target.link(l).parent;
    if (parent >= 0) correction[l] = correction[parent];
    if (!mapped[l]) continue;
    ++out.mapped_links;
    const auto& m = *std::find_if(map.links.begin(), map.links.end(),
                                  [&](const auto& e) { return e.link == target.link(l).name; });
    const int s = bound[l].source;
    const int aim = AimChild(target, l, m.aim, map.path, m.place);
    const int source_aim = AimChild(source, s, m.source_aim, map.path, m.place);
    if (aim >= 0 && source_aim >= 0) {
      const Eigen::Vector3d target_direction =
          target_data.link_origin_in_world[aim] - target_data.link_origin_in_world[l];
      const Eigen::Vector3d source_direction =
          facing *
          (source_data.link_origin_in_world[source_aim] - source_data.link_origin_in_world[s]);
      if (target_direction.norm() > 1e-6 && source_direction.norm() > 1e-6) {
        correction[l] = ShortestRotation(target_direction, source_direction);
      }
    }
    bound[l].offset = (facing * source_data.world_from_link_rotation[s]).transpose() *
                      correction[l] * target_data.world_from_link_rotation[l];
  }

  const int frames = static_cast<int>(source_motion.rows());
  Eigen::MatrixXd motion(frames, target.num_dof());
  Eigen::VectorXd q = target.DefaultPose();
  std::vector<Eigen::Matrix3d> world(target.num_links());
  for (int f = 0; f < frames; ++f) {
    ForwardKinematics(source, source_motion.row(f).transpose(), &source_data);
    for (int l = 0; l < target.num_links(); ++l) {
      const Link& link = target.link(l);
      const Eigen::Matrix3d parent_world =
          link.parent >= 0 ? world[link.parent] : Eigen::Matrix3d::Identity();
      double* coordinates = q.data() + link.first_dof;
      if (mapped[l]) {
        const Eigen::Matrix3d wanted =
            facing * source_data.world_from_link_rotation[bound[l].source] * bound[l].offset;
        const Eigen::Matrix3d joint_rotation =
            link.parent_from_joint.RotationMatrix().transpose() * parent_world.transpose() * wanted;
        switch (link.joint.type) {
          case JointType::kFree:
          case JointType::kBall:
            SetLinkLocalRotation(target, l, parent_world.transpose() * wanted, &q);
            break;
          case JointType::kHinge:
            coordinates[0] = HingeAngle(joint_rotation, link.joint.axis, coordinates[0]);
            break;
          case JointType::kUniversal:
            NearestJointAngles(link, joint_rotation, coordinates);
            break;
          default:
            break;  // fixed and slider joints have no rotation to take
        }
        if (l == 0) {
          const Eigen::Vector3d origin =
              out.scale * (facing * source_data.link_origin_in_world[bound[l].source]);
          const Eigen::Vector3d t = link.parent_from_joint.RotationMatrix().transpose() *
                                    (origin - link.parent_from_joint.translation);
          for (int k = 0; k < 3; ++k) coordinates[k] = t[k];
        }
        for (int d = link.first_dof; d < link.first_dof + link.num_dof; ++d) {
          const Dof& dof = target.dof(d);
          const double clamped = std::clamp(q[d], dof.lower, dof.upper);
          out.clamped += clamped != q[d];
          q[d] = clamped;
        }
      }
      world[l] = parent_world * link.parent_from_joint.RotationMatrix() *
                 JointTransform(link, coordinates).RotationMatrix();
    }
    motion.row(f) = q.transpose();
  }
  out.frames = frames;
  return motion;
}

}  // namespace mc
