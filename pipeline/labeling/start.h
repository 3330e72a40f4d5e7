#pragma once

// Finding the subject in a frame's point cloud with no labels and no known
// pose (no T-pose): the start of tracking, and its restart after a loss.
//
// Hypotheses: the model's default pose, turned about the world's up axis by
// each of yaw_steps headings and moved so that its markers' centroid sits on
// the robust centroid of the points. Each hypothesis is refined ICP-style: label with the
// exact assignment under a gate, solve the marker IK on those labels, shrink
// the gate (gate_schedule_m) and repeat, so that the limbs are pulled from
// the default pose to where their markers are; where markers are left out,
// once more from the pose reached (second_schedule_m), kept when it explains
// more of them. The hypothesis that explains most markers within
// accept_gate_m (then the lowest RMS distance) wins; it is accepted when it
// explains at least min_fraction of the markers.
// Hypotheses run in parallel (threads).

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "core/kinematics/marker_ik.h"
#include "core/kinematics/model.h"

namespace mc {

struct StartOptions {
  // false: only the default pose (heading as in the model), centred on the
  // points: the seed paper's start from a known pose.
  bool search_heading = true;
  // 24, not 12: each heading's ICP can settle in another minimum on a
  // difference in the model's last digits; with 15 degrees between headings
  // two neighbours reach the right pose (a calibrated Plug-in Gait model
  // flipped with 12 in 4 of 26 perturbations by 1e-12, in none of 62 with 24).
  int yaw_steps = 24;
  std::vector<double> gate_schedule_m = {0.4, 0.3, 0.2, 0.14, 0.1, 0.07, 0.05, 0.035, 0.025};
  // A second descent from the pose the first one reached: a limb whose
  // markers fell out of the shrinking gate while it was still far off (a
  // wrist 30-60 mm away at 25 mm) never pulls again in the first; from the
  // converged body it is within these gates and labels (retargeted CMU 131_02
  // on human115: the right heading then explains 38 of 39 markers, not 36, and
  // wins over a neighbour that held a wrist marker on the other one's point).
  // Run only when the first leaves a marker out but explains min_fraction
  // of them; kept only when it explains more. Empty: none.
  std::vector<double> second_schedule_m = {0.1, 0.07, 0.05, 0.035, 0.025};
  double accept_gate_m = 0.02;
  double min_fraction = 0.6;
  // Where no frame of a trial gives a start with min_fraction, mc-label
  // starts from the best search of the trial when it explains at least this
  // fraction (label.h): a subject crouched in starting blocks explains 32 of
  // 55 markers, and tracking from there labels the rest as they come into
  // reach. 0: any; min_fraction: no such start. The labeling from it is
  // kept when it labels on average at least confirm_fraction of the
  // markers per tracked frame.
  double fallback_fraction = 0.35;
  double confirm_fraction = 0.6;
  // The best searches of this many frames (at least 24 frames apart) are
  // tried in turn, best first, until tracking from one is confirmed: the
  // best frame's start may hold a limb on points of markers the model does
  // not have. 1: only the best.
  int fallback_tries = 3;
  // Points farther than this from the points' median (horizontally) are
  // left out of the centroid (ghosts, other subjects).
  double centroid_radius_m = 1.2;
  MarkerIkOptions ik = DefaultIkOptions();

  static MarkerIkOptions DefaultIkOptions() {
    MarkerIkOptions ik;
    ik.max_iterations = 8;
    // Firm: a start's early labels are partly wrong; small steps from the
    // current hypothesis keep limbs from twisting into a distant minimum.
    ik.prior_rotation_weight = 1e-3;
    ik.prior_translation_weight = 1e-3;
    return ik;
  }
  // Throws std::invalid_argument naming the field and the rule it breaks.
  void Validate() const;
};

struct StartResult {
  bool accepted = false;
  Eigen::VectorXd q;  // the best hypothesis' pose (empty when none ran)
  int explained = 0;  // markers within accept_gate_m of a point
  double rms_m = 0;   // RMS distance of those
  int hypotheses = 0;
};

class StartSearch {
 public:
  // up: the world's up direction (unit). max_points: the largest frame.
  StartSearch(const Model& model, const StartOptions& options, const Eigen::Vector3d& up,
              int threads, int max_points);
  ~StartSearch();

  StartResult Find(const Eigen::Vector3d* points, int num_points);

 private:
  struct Worker;
  const Model& model_;
  StartOptions options_;
  Eigen::Vector3d up_;
  int threads_;
  Eigen::VectorXd default_pose_;
  std::vector<Eigen::Vector3d> default_markers_;
  Eigen::Vector3d default_centroid_;
  std::vector<std::unique_ptr<Worker>> workers_;
};

}  // namespace mc
