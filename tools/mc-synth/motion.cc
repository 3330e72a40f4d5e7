#include "tools/mc-synth/motion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>

#include "core/geometry/rotation.h"
#include "core/kinematics/kinematics.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double SmoothStep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// How much of each activity is active at time t; they sum to 1.
struct ActivityWeights {
  double walk = 0, turn = 0, arms = 0, squat = 0;
};

ActivityWeights WeightsAt(MotionKind kind, double t, double duration) {
  ActivityWeights w;
  switch (kind) {
    case MotionKind::kWalk:
      w.walk = 1;
      return w;
    case MotionKind::kTurn:
      w.turn = 1;
      return w;
    case MotionKind::kArms:
      w.arms = 1;
      return w;
    case MotionKind::kSquat:
      w.squat = 1;
      return w;
    case MotionKind::kMix:
      break;
  }
  // Four equal phases with 0.6 s cross-fades.
  const double phase = duration / 4.0;
  const double fade = std::min(0.6, phase / 3.0);
  double* slots[4] = {&w.walk, &w.turn, &w.arms, &w.squat};
  double total = 0;
  for (int i = 0; i < 4; ++i) {
    double start = i * phase, end = (i + 1) * phase;
    double rise = i == 0 ? 1.0 : SmoothStep((t - start + fade / 2) / fade);
    double fall = i == 3 ? 1.0 : 1.0 - SmoothStep((t - end + fade / 2) / fade);
    *slots[i] = rise * fall;
    total += *slots[i];
  }
  for (double* s : slots) *s /= total;
  return w;
}

// A desired local rotation (small-angle rotation vector in the joint frame,
// whose axes match the world's in the default pose: x forward, y left, z up).
using Pose = std::map<std::string, Eigen::Vector3d>;

// Limb conventions: a hanging limb flexes forward by a rotation about -y; a
// left limb abducts by a rotation about +x, a right one about -x.
Eigen::Vector3d Limb(double flex, double abduction, double twist, bool left) {
  return Eigen::Vector3d(left ? abduction : -abduction, -flex, left ? twist : -twist);
}

struct LegGeometry {
  double thigh = 0, shank = 0;
};

double LegHeight(const LegGeometry& leg, double hip_flex, double knee_flex) {
  return leg.thigh * std::cos(hip_flex) + leg.shank * std::cos(knee_flex - hip_flex);
}

// Adds a desired rotation to a joint's coordinates, projected on its axes.
void AddJointRotation(const Link& link, const Eigen::Vector3d& omega, Eigen::VectorXd* q) {
  const int i = link.first_dof;
  switch (link.joint.type) {
    case JointType::kBall:
      q->segment<3>(i) += omega;
      break;
    case JointType::kUniversal:
      (*q)[i] += omega.dot(link.joint.axis.normalized());
      (*q)[i + 1] += omega.dot(link.joint.axis2.normalized());
      break;
    case JointType::kHinge:
      (*q)[i] += omega.dot(link.joint.axis.normalized());
      break;
    default:
      break;
  }
}

}  // namespace

bool ParseMotionKind(const std::string& text, MotionKind* kind) {
  static const std::map<std::string, MotionKind> kNames = {{"walk", MotionKind::kWalk},
                                                           {"turn", MotionKind::kTurn},
                                                           {"arms", MotionKind::kArms},
                                                           {"squat", MotionKind::kSquat},
                                                           {"mix", MotionKind::kMix}};
  auto it = kNames.find(text);
  if (it == kNames.end()) return false;
  *kind = it->second;
  return true;
}

Eigen::MatrixXd ProceduralMotion(const Model& model, const ProceduralMotionOptions& options) {
  if (model.num_links() == 0 || model.link(0).joint.type != JointType::kFree) {
    throw std::invalid_argument("the procedural motion needs a model whose root joint is free");
  }
  const int num_frames =
      std::max(1, static_cast<int>(std::lround(options.duration_s * options.frame_rate_hz)));
  const double dt = 1.0 / options.frame_rate_hz;
  const Eigen::VectorXd default_pose = model.DefaultPose();
  const Eigen::VectorXd lower = model.LowerLimits(), upper = model.UpperLimits();

  LegGeometry leg;
  if (int knee = model.FindLink("knee_l"); knee >= 0) {
    leg.thigh = model.link(knee).parent_from_joint.translation.norm();
  }
  if (int ankle = model.FindLink("ankle_l"); ankle >= 0) {
    leg.shank = model.link(ankle).parent_from_joint.translation.norm();
  }

  // Seeded slow sinusoids for the DOF no named motion drives.
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> frequency(0.15, 0.6), phase(0, 2 * kPi);
  std::vector<double> generic_frequency(model.num_dof()), generic_phase(model.num_dof());
  for (int d = 0; d < model.num_dof(); ++d) {
    generic_frequency[d] = frequency(rng);
    generic_phase[d] = phase(rng);
  }

  Eigen::MatrixXd motion(num_frames, model.num_dof());
  KinematicsData data(model);
  Eigen::Vector3d position = options.centre + Eigen::Vector3d(options.path_radius_m, 0, 0);
  double heading = kPi / 2;  // tangent of the circle, counter-clockwise
  double gait_phase = 0;
  const double stride_hz = 0.9;
  const double turn_rate = 2 * kPi / std::max(2.0, options.duration_s / 4.0);

  for (int f = 0; f < num_frames; ++f) {
    const double t = f * dt;
    const ActivityWeights w = WeightsAt(options.kind, t, options.duration_s);
    const double stepping = w.walk + 0.5 * w.turn;
    const double squat_depth = w.squat * 0.5 * (1 - std::cos(2 * kPi * t / 3.0));
    const double arm_cycle = 2 * kPi * t / 4.0;
    const double s = std::sin(gait_phase), c = std::cos(gait_phase);

    Pose pose;
    double hip_l = stepping * 25 * kDeg * s + squat_depth * 95 * kDeg;
    double hip_r = -stepping * 25 * kDeg * s + squat_depth * 95 * kDeg;
    double knee_l = stepping * (8 + 28 * (1 - c)) * kDeg + squat_depth * 115 * kDeg;
    double knee_r = stepping * (8 + 28 * (1 + c)) * kDeg + squat_depth * 115 * kDeg;
    pose["hip_l"] = Limb(hip_l, 4 * kDeg, 0, true);
    pose["hip_r"] = Limb(hip_r, 4 * kDeg, 0, false);
    // Knees flex backwards: +y.
    pose["knee_l"] = Eigen::Vector3d(0, knee_l, 0);
    pose["knee_r"] = Eigen::Vector3d(0, knee_r, 0);
    // Ankles: dorsiflexion is a rotation about -y of the foot (toes up).
    pose["ankle_l"] = Eigen::Vector3d(0, -(stepping * 10 * kDeg * c + squat_depth * 25 * kDeg), 0);
    pose["ankle_r"] = Eigen::Vector3d(0, -(-stepping * 10 * kDeg * c + squat_depth * 25 * kDeg), 0);
    pose["toes_l"] = Eigen::Vector3d(0, -stepping * 15 * kDeg * std::max(0.0, -s), 0);
    pose["toes_r"] = Eigen::Vector3d(0, -stepping * 15 * kDeg * std::max(0.0, s), 0);

    const double raise = w.arms * 0.5 * (1 - std::cos(arm_cycle));  // 0..1
    const double swing = w.arms * std::sin(2 * arm_cycle);
    pose["shoulder_l"] = Limb(-stepping * 20 * kDeg * s + raise * 70 * kDeg + swing * 20 * kDeg,
                              (10 + 60 * raise) * kDeg + squat_depth * 10 * kDeg, 0, true);
    pose["shoulder_r"] = Limb(stepping * 20 * kDeg * s + raise * 40 * kDeg - swing * 20 * kDeg,
                              (10 + 80 * raise) * kDeg + squat_depth * 10 * kDeg, 0, false);
    pose["elbow_l"] = Limb((15 + stepping * 12 * (1 + s) + 60 * raise) * kDeg, 0, 0, true);
    pose["elbow_r"] = Limb((15 + stepping * 12 * (1 - s) + 30 * raise) * kDeg, 0, 0, false);
    pose["wrist_l"] = Limb(10 * kDeg * swing, 5 * kDeg, 0, true);
    pose["wrist_r"] = Limb(-10 * kDeg * swing, 5 * kDeg, 0, false);
    pose["clavicle_l"] = Eigen::Vector3d(raise * 10 * kDeg, 0, 0);
    pose["clavicle_r"] = Eigen::Vector3d(-raise * 10 * kDeg, 0, 0);
    // Trunk: twist against the pelvis while walking, lean forward in a squat.
    pose["spine"] = Eigen::Vector3d(0, squat_depth * 20 * kDeg, -stepping * 5 * kDeg * s);
    pose["chest"] = Eigen::Vector3d(0, squat_depth * 10 * kDeg, -stepping * 4 * kDeg * s);
    pose["neck"] = Eigen::Vector3d(0, 6 * kDeg * std::sin(2 * kPi * t / 5.0), 0);
    pose["head"] = Eigen::Vector3d(0, 0, 15 * kDeg * std::sin(2 * kPi * t / 6.0));

    Eigen::VectorXd generic = Eigen::VectorXd::Zero(model.num_dof());
    for (int d = 6; d < model.num_dof(); ++d) {
      if (!model.dof(d).rotational) continue;
      generic[d] = options.generic_amplitude_rad *
                   std::sin(2 * kPi * generic_frequency[d] * t + generic_phase[d]);
    }
    // Named joints follow the activity, with a third of the generic motion on
    // top so that their other axes (twist, side bend) move too.
    for (const auto& [name, omega] : pose) {
      int link = model.FindLink(name);
      if (link < 0) continue;
      const Link& l = model.link(link);
      generic.segment(l.first_dof, l.num_dof) /= 3.0;
    }
    Eigen::VectorXd q = default_pose + generic;
    for (const auto& [name, omega] : pose) {
      int link = model.FindLink(name);
      if (link >= 0) AddJointRotation(model.link(link), omega, &q);
    }
    for (int d = 6; d < model.num_dof(); ++d) q[d] = std::clamp(q[d], lower[d], upper[d]);

    // Root: keep the stance leg on the floor, bob and sway a little, face the
    // walking direction.
    // The pelvis lean tilts the thighs too.
    const double lean = squat_depth * 15 * kDeg;
    double height_drop = 0;
    if (leg.thigh > 0 && leg.shank > 0) {
      double full = leg.thigh + leg.shank;
      height_drop = full - std::max(LegHeight(leg, hip_l + lean, knee_l),
                                    LegHeight(leg, hip_r + lean, knee_r));
    }
    Eigen::Matrix3d root_rotation =
        (Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(lean, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(stepping * 3 * kDeg * s, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    Eigen::Matrix3d default_root_rotation = ExpSO3(default_pose.segment<3>(3));
    q.segment<3>(0) = Eigen::Vector3d(position.x(), position.y(), default_pose[2] - height_drop);
    q.segment<3>(3) = LogSO3(root_rotation * default_root_rotation);
    // The height model is approximate: lift the body where a marker would go
    // through the floor (markers sit ~1 cm off the skin).
    ForwardKinematics(model, q, &data);
    double lowest = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& x : data.marker_in_world) lowest = std::min(lowest, x.z());
    const double floor_clearance = options.centre.z() + 0.01;
    if (lowest < floor_clearance) q[2] += floor_clearance - lowest;
    motion.row(f) = q.transpose();

    // Advance the path.
    const double speed = w.walk * options.walking_speed_mps;
    const double omega_path = options.path_radius_m > 0 ? speed / options.path_radius_m : 0;
    heading += (omega_path + w.turn * turn_rate) * dt;
    position += speed * dt * Eigen::Vector3d(std::cos(heading), std::sin(heading), 0);
    gait_phase += 2 * kPi * stride_hz * (w.walk + 0.6 * w.turn) * dt;
  }
  return motion;
}

Eigen::MatrixXd ResampleMotion(const Model& model, const Eigen::MatrixXd& motion, double rate_in_hz,
                               double rate_out_hz) {
  if (motion.rows() == 0 || rate_in_hz == rate_out_hz) return motion;
  const double duration = (motion.rows() - 1) / rate_in_hz;
  const int out_frames = static_cast<int>(std::floor(duration * rate_out_hz + 1e-9)) + 1;
  Eigen::MatrixXd out(out_frames, motion.cols());
  for (int f = 0; f < out_frames; ++f) {
    const double x = f * rate_in_hz / rate_out_hz;
    const int i = std::min(static_cast<int>(std::floor(x)), static_cast<int>(motion.rows()) - 1);
    const int j = std::min(i + 1, static_cast<int>(motion.rows()) - 1);
    const double alpha = x - i;
    const Eigen::VectorXd q0 = motion.row(i).transpose(), q1 = motion.row(j).transpose();
    out.row(f) = Integrate(model, q0, alpha * Difference(model, q0, q1)).transpose();
  }
  return out;
}

}  // namespace mc
