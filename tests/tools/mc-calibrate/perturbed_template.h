#pragma once

// A subject calibration's template made from the truth: every segment ending
// at a moving joint scaled by a factor in [1 - length_change, 1 +
// length_change], every marker moved by up to offset_change_m per axis
// (seeded). Segments ending at a fixed joint keep their length: no data can
// tell where a rigid attachment sits.

#include <cstdint>
#include <random>

#include "core/kinematics/model.h"
#include "pipeline/subject/subject_template.h"

namespace mc::test {

inline SubjectTemplate PerturbedTemplate(const Model& truth, uint64_t seed, double length_change,
                                         double offset_change_m) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> factor(1 - length_change, 1 + length_change),
      shift(-offset_change_m, offset_change_m);
  SubjectTemplate result;
  result.model = truth;
  for (int l = 1; l < truth.num_links(); ++l) {
    if (truth.link(l).joint.type == JointType::kFixed) continue;
    result.model.mutable_link(l).parent_from_joint.translation *= factor(rng);
  }
  for (int m = 0; m < truth.num_markers(); ++m) {
    result.model.mutable_marker(m).marker_in_link +=
        Eigen::Vector3d(shift(rng), shift(rng), shift(rng));
  }
  result.offset_known.assign(truth.num_markers(), 1);
  return result;
}

}  // namespace mc::test
