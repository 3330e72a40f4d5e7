#pragma once

// Left/right symmetry as a check on labels found from unlabeled points
// (subject_from_points.h). A consistent exchange of two markers of one side
// over a whole trial (CMU 85_02, damage seed 3: LWRA and LFIN, on the
// forearm and the hand) is fitted by the calibration as well as the truth:
// each marker's offset moves to where the other sits, the residual does not
// show it. Its twin on the other side does: a marker with a mirror twin
// (L*/R*, as MirrorLinkName reads names) should have an offset close to its
// twin's mirrored into its own link (the twin link's frame mirrored across
// the template's sagittal plane), but a joint zero the data leave
// undetermined turns a link's offsets; its points should lie from the
// markers around it as its twin's do from theirs, whatever the gauge. When
// exchanging the labels of two markers on one link or on links a joint or
// two apart makes their distances to their neighbours agree much better
// with their twins', and the calibration with the exchange fits no worse,
// the exchange stands. Exchanging the
// twins instead would make the sides agree as well: the side whose exchange
// brings the distances nearer the template's is exchanged.

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "core/kinematics/model.h"
#include "pipeline/subject/subject_calibration.h"
#include "pipeline/subject/subject_frames.h"
#include "pipeline/subject/subject_template.h"

namespace mc {

struct MirrorCheckOptions {
  // A pair is a candidate when the median distances of its two markers to
  // the markers on the links around them misfit their twins' by over this
  // (the median over the neighbours of the difference in units of the twin
  // distance's spread over the frames, distance_sigma_m added) ...
  double min_misfit = 2.0;
  double distance_sigma_m = 0.005;
  // Only neighbours whose distance to the twin spreads by at most this
  // over the frames count (rigid with it: one link, or a joint that hardly
  // moves); a pair with none is not judged.
  double max_spread_m = 0.01;
  // ... and, the labels exchanged, by under this fraction of it.
  double max_ratio = 0.5;
  // Recalibrated with the exchange, the fit may be worse by at most this
  // factor (all-frames RMS).
  double max_residual_growth = 1.02;
  // Links at most this many joints apart on the parent chain are
  // neighbours (0: same link only). 2: CMU's forearm and hand have a wrist
  // between them.
  int max_link_steps = 2;
  // Candidates recalibrated per check, best first.
  int max_candidates = 4;
  // Frames per trial whose distances are measured.
  int max_frames = 400;
  // A pair the calibration refused is not recalibrated by a later check
  // (the next strict round's) while the evidence it was refused on stands
  // (CMU 85_02 seeds 3 and 4: RSHO/RELB refused in rounds 2 and 3 on the
  // same labels, a ~4 s fit each time). It is tried again when the two
  // markers' labels changed in over retry_label_fraction of the frames
  // either is labeled in, when its twins' distances misfit (as labeled or
  // exchanged, the neighbours' labels) moved by over retry_misfit_change of
  // the refused one, or when the refusal was narrow: the fit grew by under
  // max_residual_growth + retry_margin (another calibration might not).
  double retry_label_fraction = 0.01;
  double retry_misfit_change = 0.1;
  double retry_margin = 0.02;
  // Each candidate is first judged by a cheap fit (screen_trial_frames
  // frames per trial, evenly spaced; screen_fit_frames in the joint fit,
  // screen_max_iterations) against the same cheap fit without it: one whose
  // fit grows by over screen_max_growth there is refused without the full
  // recalibration (a ~4 s fit on CMU 85_02), the others are recalibrated
  // and judged as above. 0 screen_trial_frames: no screen. The screen's
  // limit (>= max_residual_growth) at max_residual_growth + retry_margin or
  // more makes its refusals never narrow ones. On CMU 85_02 seed 3 the
  // screen's growths were 1.08, 0.96 and 1.12 where the calibration's were
  // 1.07, 0.97 and 1.09 (refused, exchanged, refused).
  int screen_trial_frames = 200;
  int screen_fit_frames = 30;
  int screen_max_iterations = 10;
  double screen_max_growth = 1.04;

  // Throws OptionsError naming the field.
  void Validate() const;
};

// Each marker's twin and the map of the twin's offset into the marker's link,
// mirrored, from the template in its default pose.
struct MirrorMap {
  std::vector<int> twin;                  // per marker: its twin, or -1
  std::vector<Eigen::Matrix3d> mirrored;  // per marker: offset_in_link ~ mirrored * twin's offset
  Eigen::Vector3d normal = Eigen::Vector3d::UnitY();  // the sagittal plane's, in the world
  int num_pairs = 0;

  // |offset - mirrored * twin's offset| in `model` (NaN without a twin).
  double Disagreement(const Model& model, int marker, const Eigen::Vector3d& offset) const;
};

// The sagittal plane's normal is the mean difference of the twin links'
// segment directions (and, without twin links, of the twin markers' places).
MirrorMap MakeMirrorMap(const Model& template_model);

struct MirrorExchange {
  std::string marker_a, marker_b;
  int round = -1;  // of the alternation whose calibration it followed
  // The two markers' median distances to their neighbours against their
  // twins' (MirrorCheckOptions::min_misfit), as labeled and exchanged.
  double distances_before = 0, distances_after = 0;
  // Their offsets against their twins' mirrored ones (RMS over the two, m),
  // calibrated as labeled and recalibrated exchanged: reported, no test (a
  // joint zero the data leave undetermined turns a link's offsets).
  double offsets_before_m = 0, offsets_after_m = 0;
  // The calibration's all-frames RMS without and with it.
  // Refused by the screen (MirrorCheckOptions::screen_trial_frames): these
  // residuals and offsets_after_m are the screen's cheap fits'.
  double residual_before_m = 0, residual_after_m = 0;
  bool screened = false;
  // The screen's residuals (0 without a screen).
  double screen_before_m = 0, screen_after_m = 0;
  bool accepted = false;
};

// A candidate a later check kept without recalibrating it: refused before
// on the same evidence (MirrorCheckOptions::retry_label_fraction).
struct MirrorSkip {
  std::string marker_a, marker_b;
  int round = -1;                                    // of the check that skipped it
  int refused_round = -1;                            // of the check whose refusal stands
  double distances_before = 0, distances_after = 0;  // now (MirrorExchange)
  double labels_changed = 0;  // fraction of the pair's labeled frames changed since
};

// A refusal and the evidence it was made on.
struct MirrorRefusal {
  int a = -1, b = -1;
  int round = -1;
  double distances_before = 0, distances_after = 0;
  double residual_growth = 0;  // residual_after_m / residual_before_m
  // Per unlabeled trial, markers a's and b's positions (frames x 6: a then b).
  std::vector<Eigen::MatrixXd> labels;
};

// What the checks of one alternation decided, for the later ones.
struct MirrorHistory {
  std::vector<std::pair<int, int>> exchanged;  // accepted: not tried again
  std::vector<MirrorRefusal> refused;          // the last refusal per pair
};

struct MirrorCheckResult {
  std::vector<MirrorExchange> tried;           // accepted or not, in the order tried
  std::vector<MirrorSkip> skipped;             // refused before, evidence unchanged
  std::vector<std::pair<int, int>> exchanged;  // the accepted ones' marker indices
  SubjectCalibrationResult calibrated;         // with the accepted exchanges (else the one given)
  int fits = 0;                                // joint fits run (the screen's included)
};

// Looks for exchanges in trials[first..] (the unlabeled trials' labels; the
// ones before are labeled trials, left alone) given `calibrated`, their
// calibration from `subject_template` with `calibration`. Accepted
// exchanges are made in *trials (their columns swapped) and recalibrated.
// With a history (may be null): pairs exchanged before are not tried again,
// pairs refused before only on new evidence (MirrorCheckOptions); this
// check's decisions (`round`) are added to it.
MirrorCheckResult CheckMirrorExchanges(const SubjectTemplate& subject_template,
                                       const MirrorMap& mirror, std::vector<TrialMarkers>* trials,
                                       int first, SubjectCalibrationResult calibrated,
                                       const SubjectCalibrationOptions& calibration,
                                       const MirrorCheckOptions& options, int round,
                                       MirrorHistory* history);

// Swaps markers a and b in every frame of a trial.
void ExchangeMarkers(TrialMarkers* trial, int a, int b);

}  // namespace mc
