#include "pipeline/labeling/backward_run.h"

#include "core/kinematics/kinematics.h"

namespace mc {

std::vector<Eigen::VectorXd> MirroredHistory(const Model& model, const TrialLabels& labels,
                                             int64_t seed, int frames) {
  const int D = labels.dof;
  const Eigen::Map<const Eigen::VectorXd> q_seed(&labels.q[seed * D], D);
  std::vector<Eigen::VectorXd> history;
  for (int64_t k = frames; k >= 1; --k) {
    const int64_t past = seed - k;
    if (past < 0 || !labels.tracked[past]) continue;
    const Eigen::Map<const Eigen::VectorXd> q_past(&labels.q[past * D], D);
    history.push_back(Integrate(model, q_seed, Difference(model, q_past, q_seed)));
  }
  history.push_back(q_seed);
  return history;
}

void FollowingHistory(const TrialLabels& labels, int64_t seed, int frames,
                      std::vector<Eigen::VectorXd>* history) {
  const int D = labels.dof;
  int64_t newest = seed;
  while (newest + 1 < labels.num_frames() && newest - seed < frames && labels.tracked[newest + 1]) {
    ++newest;
  }
  history->resize(newest - seed + 1);
  for (int64_t t = newest; t >= seed; --t) {
    (*history)[newest - t] = Eigen::Map<const Eigen::VectorXd>(&labels.q[t * D], D);
  }
}

BackwardRun::BackwardRun(const Model& model, Tracker* tracker)
    : tracker_(tracker),
      points_(model.num_markers()),
      flags_(model.num_markers()),
      confidence_(model.num_markers()),
      q_(model.num_dof()),
      view_{points_.data(), flags_.data(), confidence_.data(), q_.data()} {}

}  // namespace mc
