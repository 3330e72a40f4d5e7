#pragma once

// Links-only markers (a marker set that gives a marker's link but leaves its
// offset out) in a calibration from unlabeled points: the labeler's start
// search and tracker need every marker they label at a rough place on its
// link, so only the markers with offsets can start. Those must be enough to
// place the body: at least kMinMarkersWithOffsets of them, and every link
// that carries a links-only marker placed by a marker with an offset on it
// or on a link below it (or, through a fixed joint, on its parent). A link
// no such marker places has its joint free of every labeled point, so the
// points of its links-only markers could not be told from any other point.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "pipeline/subject/subject_calibration.h"
#include "pipeline/subject/subject_frames.h"
#include "pipeline/subject/subject_template.h"

namespace mc {

inline constexpr int kMinMarkersWithOffsets = 6;

struct LinksOnlyMarkers {
  std::vector<int> markers;      // links-only markers (weight > 0, no offset)
  int markers_with_offsets = 0;  // weighted markers with an offset
  // Links carrying links-only markers that no marker with an offset places,
  // each with those markers' names.
  std::vector<std::pair<std::string, std::vector<std::string>>> unplaced_links;
};

// `labeled` (empty, or one flag per model marker): links-only markers that
// labeled trials place (their labels give the offsets a start needs); they
// count as markers with offsets here.
LinksOnlyMarkers FindLinksOnlyMarkers(const SubjectTemplate& subject_template,
                                      const std::vector<char>& labeled = {});

// Per model marker: a links-only marker labeled in at least min_fraction of
// the frames of one of `labeled_trials` (which then places it). Empty when
// no labeled trial is given.
std::vector<char> LinksOnlyLabeledIn(const SubjectTemplate& subject_template,
                                     const std::vector<TrialMarkers>& labeled_trials,
                                     double min_fraction);

// Throws InputError naming the marker-set file (or the template where the
// set came with it), the links that lack offsets and what to do, when the
// markers with offsets (and the links-only markers `labeled` trials place,
// LinksOnlyLabeledIn) cannot start a calibration from unlabeled points.
void CheckLinksOnlyStart(const SubjectTemplate& subject_template,
                         const std::vector<char>& labeled = {});

// The template with its links-only markers (but those `labeled` trials
// place) out of the labeling and the calibration (weight 0; marked as
// known, so that the calibration treats the rest as a set with every offset
// given, and places the labeled ones from their labels).
SubjectTemplate WithoutLinksOnlyMarkers(const SubjectTemplate& subject_template,
                                        const std::vector<char>& labeled = {});

// Finding a links-only marker among the unlabeled points once the others
// are labeled and calibrated: its point moves rigidly with its link, so in
// the link's frame (the IK pose of each frame) the points no marker holds
// gather at its offset, while ghosts and the markers of other links spread.
struct LinksOnlyFindOptions {
  int max_frames = 200;             // frames searched, spread evenly over the trials
  double cluster_radius_m = 0.025;  // a point within this of the cluster's centre is in it
  // A cluster must hold a point in at least this fraction of the frames
  // searched (a marker seen half the time is found; a ghost is nowhere twice).
  double min_frame_fraction = 0.5;
  double reach_m = 0.6;  // points farther than this from the link's joint are not searched
  // Undetermined markers whose link shows clusters hold them as placeholders
  // in the labelings after the search (LinksOnlyMarkerResult::placeholder).
  bool placeholders = true;
  // Throws OptionsError naming the field.
  void Validate() const;
};

struct LinksOnlyMarkerResult {
  std::string name, link;
  bool found = false;
  // Where its cluster sits in its link's frame (the model searched with).
  Eigen::Vector3d offset = Eigen::Vector3d::Constant(NAN);
  double frame_fraction = 0;  // of the frames searched: a point of its cluster in them
  double spread_m = NAN;      // RMS distance of the cluster's points from `offset`
  std::string reason;         // why it stays undetermined
  // Undetermined, but its slot held one of its link's clusters (`offset`,
  // `frame_fraction`, `spread_m` are that cluster's) in the labelings after
  // the search: a point that moves with the link and no marker explains is
  // otherwise taken by a marker with an offset near it. Which of the link's
  // links-only markers the cluster is stays unknown, so its labels are not
  // written under the marker's name.
  bool placeholder = false;
};

// For every links-only marker of `links_only` (weight 0 in `model`, which
// labeled `labels`; `confident` are those labels' positions, trial by
// trial): the clusters of points no marker holds, in its link's frame. A
// marker is found when it is its link's only links-only marker and exactly
// one cluster moves with the link; several links-only markers on one link
// (or more clusters than such markers) stay undetermined: a link alone does
// not say which cluster is which marker. Those hold their link's clusters as
// placeholders (options.placeholders; densest cluster first, one per marker).
std::vector<LinksOnlyMarkerResult> FindLinksOnlyMarkerPoints(
    const Model& model, const LinksOnlyMarkers& links_only,
    const std::vector<const PointsData*>& points, const std::vector<LabelsData>& labels,
    const std::vector<TrialMarkers>& confident, double min_marker_fraction,
    const LinksOnlyFindOptions& options, int threads);

// `markers`' labels removed from `labels` (made on `points`): their points
// join the unlabeled ones (the placeholders' labels, which name no marker).
void RemoveMarkerLabels(const PointsData& points, const std::vector<int>& markers,
                        LabelsData* labels);

// Decoys (formats/subject/model_file.h) in labeled trials: clusters of
// unlabeled points that move with a link (as a links-only marker's do, the
// same search), none within options.cluster_radius_m of one of the link's
// markers (a marker's own point left unlabeled a while). `model` is
// calibrated; `trials` are the labels' positions, `labels` the files (their
// unlabeled points), trial by trial.
struct DecoyFindOptions {
  // The search (frames, cluster radius, reach); its min_frame_fraction is
  // replaced by the one below.
  LinksOnlyFindOptions search;
  // A decoy is persistent (a point of its cluster in at least this fraction
  // of the frames searched) and rigid with its link (its points' RMS
  // distance from its offset at most max_spread_m): points of other links
  // passing through a link's frame gather too, but loosely (10-17 mm on
  // pycgm_movement, where the rigid ones spread 1-6 mm).
  double min_frame_fraction = 0.8;
  double max_spread_m = 0.008;
  int max_per_link = 8;
  // Throws OptionsError naming the field.
  void Validate() const;
};
std::vector<DecoyResult> FindDecoys(const Model& model, const std::vector<TrialMarkers>& trials,
                                    const std::vector<const LabelsData*>& labels,
                                    double min_marker_fraction, const DecoyFindOptions& options,
                                    int threads);

}  // namespace mc
