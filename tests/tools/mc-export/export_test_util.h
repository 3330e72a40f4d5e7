#pragma once

// Shared by the mc-export tests: models of the repo, procedural motion, and
// forward kinematics of link origins.

#include <Eigen/Core>
#include <random>
#include <string>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "formats/subject/model_file.h"
#include "tests/support/test_support.h"
#include "tools/mc-synth/motion.h"

namespace mc::test {

inline Model RepoModel(const std::string& name) {
  return ReadModelFile((SourceDir() / "models" / (name + ".yaml")).string());
}

// `seconds` of the mixed procedural motion at 30 Hz (walk, turn, arms, squat).
inline Eigen::MatrixXd Motion(const Model& model, double seconds, uint64_t seed = 1) {
  ProceduralMotionOptions options;
  options.duration_s = seconds;
  options.seed = seed;
  return ProceduralMotion(model, options);
}

// Every link's origin in the world, per frame: [frame][link].
inline std::vector<std::vector<Eigen::Vector3d>> LinkOrigins(const Model& model,
                                                             const Eigen::MatrixXd& q) {
  KinematicsData data(model);
  std::vector<std::vector<Eigen::Vector3d>> origins(q.rows());
  for (Eigen::Index t = 0; t < q.rows(); ++t) {
    ForwardKinematics(model, q.row(t).transpose(), &data);
    origins[t] = data.link_origin_in_world;
  }
  return origins;
}

// The model with a random parent_from_joint rotation on every link (root
// included): exported rotations must absorb them.
inline Model WithRandomOrientations(Model model, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int l = 0; l < model.num_links(); ++l) {
    Eigen::Vector3d r(normal(rng), normal(rng), normal(rng));
    model.mutable_link(l).parent_from_joint.rotation = Eigen::Quaterniond(ExpSO3(r));
  }
  return model;
}

}  // namespace mc::test
