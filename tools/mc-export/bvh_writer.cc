#include "tools/mc-export/bvh_writer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <vector>

#include "core/kinematics/kinematics.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;

void AppendNumber(double value, std::string* out) {
  char buffer[32];
  // 10 significant digits: 1e-8 m at 1 m in centimetres, 1e-7 degrees.
  // std::to_chars is printf's "%.10g" (the standard says so), character for
  // character, at a third of snprintf's cost (a quarter of mc-export's time).
  const std::to_chars_result result = std::to_chars(
      buffer, buffer + sizeof(buffer), value == 0.0 ? 0.0 : value, std::chars_format::general, 10);
  out->append(buffer, result.ptr);
}

void AppendVector(const Eigen::Vector3d& v, std::string* out) {
  for (int i = 0; i < 3; ++i) {
    if (i > 0) out->push_back(' ');
    AppendNumber(v[i], out);
  }
}

std::string RotationChannels(EulerOrder order) {
  std::string text;
  for (int i = 0; i < 3; ++i) {
    if (i > 0) text += ' ';
    text += static_cast<char>('X' + EulerAxis(order, i));
    text += "rotation";
  }
  return text;
}

}  // namespace

bool Translates(const Link& link) {
  return link.joint.type == JointType::kFree || link.joint.type == JointType::kSlider;
}

bool WritesPosition(const Model& model, int link, const BvhWriteOptions& options) {
  return link > 0 && !options.rotation_only && Translates(model.link(link));
}

namespace {

// A leaf's End Site in its own frame (model units, metres).
Eigen::Vector3d EndSite(const Link& link) {
  if (link.capsule.radius > 0) {
    const Eigen::Vector3d& far = link.capsule.end.norm() >= link.capsule.start.norm()
                                     ? link.capsule.end
                                     : link.capsule.start;
    if (far.norm() > 1e-6) return far;
  }
  const Eigen::Vector3d own = link.parent_from_joint.translation;
  if (own.norm() > 1e-6) return link.parent_from_joint.RotationMatrix().transpose() * own * 0.1;
  return Eigen::Vector3d(0, 0, 0.01);
}

struct Writer {
  const Model& model;
  const BvhWriteOptions& options;
  const Eigen::Matrix3d& bvh_from_world;
  const std::vector<std::string>& names;
  std::vector<int> order;  // links, depth first
  std::string text;

  void Indent(int depth) { text.append(2 * depth, ' '); }

  void Joint(int link, int depth) {
    order.push_back(link);
    const Link& l = model.link(link);
    Indent(depth);
    text += (depth == 0 ? "ROOT " : "JOINT ") + names[link] + "\n";
    Indent(depth);
    text += "{\n";
    Indent(depth + 1);
    text += "OFFSET ";
    if (depth == 0) {
      text += "0 0 0";
    } else {
      AppendVector(bvh_from_world * l.parent_from_joint.translation * options.units_per_meter,
                   &text);
    }
    text += "\n";
    Indent(depth + 1);
    text += depth == 0 || WritesPosition(model, link, options)
                ? "CHANNELS 6 Xposition Yposition Zposition "
                : "CHANNELS 3 ";
    text += RotationChannels(options.rotation_order) + "\n";
    const std::vector<int>& children = model.Children(link);
    if (children.empty()) {
      Indent(depth + 1);
      text += "End Site\n";
      Indent(depth + 1);
      text += "{\n";
      Indent(depth + 2);
      text += "OFFSET ";
      AppendVector(bvh_from_world * EndSite(l) * options.units_per_meter, &text);
      text += "\n";
      Indent(depth + 1);
      text += "}\n";
    }
    for (int child : children) Joint(child, depth + 1);
    Indent(depth);
    text += "}\n";
  }
};

}  // namespace

Eigen::Matrix3d BvhFromWorld(const std::string& up_axis) {
  if (up_axis == "y") return Eigen::Matrix3d::Identity();
  if (up_axis == "z") {
    // Rx(-90 deg), written out so that its zeros are exact
    Eigen::Matrix3d rotation;
    rotation << 1, 0, 0, 0, 0, 1, 0, -1, 0;
    return rotation;
  }
  throw std::invalid_argument("up axis must be 'y' or 'z', not '" + up_axis + "'");
}

std::string DroppedTranslations(const Model& model, const Eigen::MatrixXd& q) {
  std::string joints;
  int count = 0;
  double worst = 0;
  for (int l = 1; l < model.num_links(); ++l) {
    const Link& link = model.link(l);
    if (!Translates(link)) continue;
    const int n = link.joint.type == JointType::kFree ? 3 : 1;
    double largest = 0;
    for (Eigen::Index t = 0; t < q.rows(); ++t) {
      largest = std::max(largest, q.row(t).segment(link.first_dof, n).norm());
    }
    worst = std::max(worst, largest);
    if (++count <= 6) {
      char buffer[64];
      std::snprintf(buffer, sizeof(buffer), " (up to %.3g m)", largest);
      joints += (count > 1 ? ", " : "") + link.name + buffer;
    }
  }
  if (count == 0) return "";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.3g", worst);
  return "--rotation-only drops the translation of " + std::to_string(count) +
         " joints below the root: " + joints + (count > 6 ? ", ..." : "") +
         "; they sit at their offsets, so the BVH is up to " + buffer +
         " m off the pose file (leave --rotation-only out to keep their position channels)";
}

std::vector<std::string> BvhJointNames(const Model& model) {
  std::vector<std::string> names;
  std::set<std::string> used;
  for (const Link& link : model.links()) {
    std::string base = link.name.empty() ? "joint" : link.name;
    for (char& c : base) {
      if (std::isspace(static_cast<unsigned char>(c)) || c == '{' || c == '}') c = '_';
    }
    std::string name = base;
    for (int k = 2; used.count(name); ++k) name = base + "_" + std::to_string(k);
    used.insert(name);
    names.push_back(name);
  }
  return names;
}

std::string BvhText(const Model& model, const Eigen::MatrixXd& q, double frame_time_s,
                    const BvhWriteOptions& options) {
  if (q.cols() != model.num_dof()) {
    throw std::invalid_argument("the poses have " + std::to_string(q.cols()) +
                                " coordinates, the model " + std::to_string(model.num_dof()));
  }
  const Eigen::Matrix3d bvh_from_world = BvhFromWorld(options.up_axis);
  const std::vector<std::string> names = BvhJointNames(model);
  Writer writer{model, options, bvh_from_world, names, {}, {}};
  writer.text = "HIERARCHY\n";
  writer.Joint(0, 0);
  std::string& text = writer.text;
  text += "MOTION\nFrames: " + std::to_string(q.rows()) + "\nFrame Time: ";
  char buffer[32];
  text.append(buffer, std::snprintf(buffer, sizeof(buffer), "%.9g\n", frame_time_s));

  const Link& root = model.link(0);
  std::vector<Eigen::Vector3d> previous(model.num_links(), Eigen::Vector3d::Zero());
  for (Eigen::Index t = 0; t < q.rows(); ++t) {
    const Eigen::VectorXd qt = q.row(t).transpose();
    bool first_value = true;
    auto put = [&](double v) {
      if (!first_value) text.push_back(' ');
      first_value = false;
      AppendNumber(v, &text);
    };
    // The root: its world pose, converted to the BVH world.
    const Rigid3d joint = JointTransform(root, qt.data() + root.first_dof);
    const Eigen::Vector3d origin = root.parent_from_joint * joint.translation;
    const Eigen::Vector3d position = bvh_from_world * origin * options.units_per_meter;
    for (int i = 0; i < 3; ++i) put(position[i]);
    for (int link : writer.order) {
      if (WritesPosition(model, link, options)) {
        // The joint's translation in the parent frame, where the OFFSET was.
        const Link& l = model.link(link);
        const Eigen::Vector3d translation =
            (l.parent_from_joint * JointTransform(l, qt.data() + l.first_dof)).translation;
        const Eigen::Vector3d written = bvh_from_world * translation * options.units_per_meter;
        for (int i = 0; i < 3; ++i) put(written[i]);
      }
      // Conjugated: every joint frame turned into the BVH world's axes.
      const Eigen::Matrix3d rotation =
          bvh_from_world * LinkLocalRotation(model, link, qt) * bvh_from_world.transpose();
      const Eigen::Vector3d angles =
          t == 0 ? MatrixToEuler(rotation, options.rotation_order)
                 : MatrixToEulerNear(rotation, options.rotation_order, previous[link]);
      previous[link] = angles;
      for (int i = 0; i < 3; ++i) put(angles[i] * kRadToDeg);
    }
    text += "\n";
  }
  return text;
}

}  // namespace mc
