#pragma once

// A backward run: a tracker (tracker.h, which knows nothing of time
// direction) started from a history of poses at and after a seed frame and
// fed the frames before it in reverse. mc-label has two backward passes on
// this one mechanism, which differ in how they are seeded and how a frame's
// labels are merged, for reasons of what each has at hand:
//   - the backward pass from a start (label.cc) runs while the forward pass
//     is still under way, from kSettleFrames past the start: the frames after
//     its seed are not tracked yet, so its history is the forward poses
//     before the seed mirrored through it (MirroredHistory). It fills frames
//     no pass tracked (before a start, a lost window), so a frame takes its
//     labels when the forward pass has none or no more;
//   - the rewind (rewind.h) runs after the forward pass over windows it
//     tracked poorly: the forward poses after its seed are the run's true
//     past (FollowingHistory), and a frame keeps the forward labels with the
//     run's additions or the better pass by the tracker's evaluation.
// Seeding the start's pass from the frames after its seed would need the
// forward pass to run on first, and labels it differently (not the same
// figures); the merge rules answer different questions (fill vs. replace).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/kinematics/model.h"
#include "formats/stage/points_file.h"
#include "pipeline/labeling/tracker.h"
#include "pipeline/labeling/trial_labels.h"

namespace mc {

// History for a run from `seed`: the tracked poses of the `frames` frames
// before it, mirrored through the seed's pose (q_seed (+) (q_seed (-) q_past)
// stands for the pose as far after it), so that the run starts with the
// motion's velocity instead of holding still; the seed's pose last.
std::vector<Eigen::VectorXd> MirroredHistory(const Model& model, const TrialLabels& labels,
                                             int64_t seed, int frames);
// History for a run from `seed`: the tracked poses after it (the run's past),
// up to `frames` of them, the latest in time first, the seed's pose last.
void FollowingHistory(const TrialLabels& labels, int64_t seed, int frames,
                      std::vector<Eigen::VectorXd>* history);

class BackwardRun {
 public:
  // Buffers for one frame of the tracker's output; tracker: the one the run
  // drives (its state is replaced at each Run).
  BackwardRun(const Model& model, Tracker* tracker);
  // view_ points into its own buffers: a copy would write the original's.
  BackwardRun(const BackwardRun&) = delete;
  BackwardRun& operator=(const BackwardRun&) = delete;

  // Starts the tracker at `history` and tracks frames seed - 1, seed - 2, ...,
  // down to `last` (inclusive). After each frame, on_frame(t, step) is
  // called with the frame's labels in view(); the run stops when it returns
  // false or the frame lost tracking (step.lost).
  template <typename OnFrame>
  void Run(const PointsData& points, const std::vector<Eigen::VectorXd>& history, int64_t seed,
           int64_t last, OnFrame&& on_frame) {
    tracker_->Start(history);
    for (int64_t t = seed - 1; t >= last && tracker_->tracking(); --t) {
      const IndexRange range = points.Points(t);
      const TrackStep step = tracker_->Step(points.position.data() + range.begin,
                                            static_cast<int>(range.size()), view_);
      if (!on_frame(t, step) || step.lost) break;
    }
  }
  // The last frame's labels.
  const FrameLabelsView& view() const { return view_; }

 private:
  Tracker* tracker_;
  std::vector<int32_t> points_;
  std::vector<uint8_t> flags_;
  std::vector<float> confidence_;
  std::vector<double> q_;
  FrameLabelsView view_;
};

}  // namespace mc
