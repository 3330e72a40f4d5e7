// Decoys: points fixed to a link that are no marker of the subject (a head
// band's extra markers, a system's virtual points). mc-calibrate subject
// finds them among a labeled trial's unlabeled points and writes them into
// the model; mc-label gives them slots of their own, so that a marker whose
// own point is missing does not take one.

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/truth.h"
#include "formats/subject/model_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"
#include "tests/tools/mc-label/label_trial.h"
#include "tools/mc-synth/synth.h"

namespace mc {
namespace {

// The extra points: on the head, 10 mm behind RBHD and above LFHD
// (models/human41.markers40.yaml): a marker whose own point is missing
// finds one inside its gate and under the outlier limit. (The virtual
// cameras are told not to merge such close blobs.)
const Eigen::Vector3d kExtraBehindRbhd(-0.08, -0.055, 0.07);
const Eigen::Vector3d kExtraAboveLfhd(0.095, 0.065, 0.105);

// `path` (a labels file) with the markers `names` unlabeled: their points
// join the unlabeled ones and their columns leave.
void UnlabelMarkers(const std::string& path, const std::vector<std::string>& names) {
  const LabelsData in = ReadLabelsFile(path);
  std::vector<int> kept;
  for (int m = 0; m < in.num_markers(); ++m) {
    if (std::find(names.begin(), names.end(), in.marker_names[m]) == names.end()) {
      kept.push_back(m);
    }
  }
  LabelsData out = in;
  out.marker_names.clear();
  for (int m : kept) out.marker_names.push_back(in.marker_names[m]);
  out.position.clear(), out.confidence.clear(), out.flags.clear(), out.point_index.clear();
  out.unlabeled_offsets.assign(1, 0);
  out.unlabeled_position.clear();
  for (int t = 0; t < in.num_frames; ++t) {
    for (int m = 0; m < in.num_markers(); ++m) {
      const bool keep = std::find(kept.begin(), kept.end(), m) != kept.end();
      const Eigen::Vector3d p = in.Position(t, m);
      if (keep) {
        for (int k = 0; k < 3; ++k) out.position.push_back(p[k]);
        out.confidence.push_back(in.confidence[in.Slot(t, m)]);
        out.flags.push_back(in.flags[in.Slot(t, m)]);
        out.point_index.push_back(-1);
      } else if (p.allFinite()) {
        out.unlabeled_position.push_back(p);
      }
    }
    const IndexRange u = in.Unlabeled(t);
    for (int64_t i = u.begin; i < u.end; ++i)
      out.unlabeled_position.push_back(in.unlabeled_position[i]);
    out.unlabeled_offsets.push_back(static_cast<int64_t>(out.unlabeled_position.size()));
  }
  WriteLabelsFile(path, out, Provenance{"decoy_test", "", "", {path}, {}, {}, ""});
}

TEST(LabelDecoys, ExtraPointsOnTheHeadAreFoundAndNeverTakenByItsMarkers) {
  test::TempDir dir;
  const std::string markers40 = (test::SourceDir() / "models" / "human41.markers40.yaml").string();
  std::string set = test::ReadTextFile(markers40);
  set += "  - {name: HX1, link: head, offset: [-0.08, -0.055, 0.07]}\n";
  set += "  - {name: HX2, link: head, offset: [0.095, 0.065, 0.105]}\n";
  test::WriteTextFile(dir.File("extra.yaml"), set);
  // 4 s under the sanitizers too: in 1.5 s of motion the head hardly turns
  // against the neck and chest, and their frames hold the extras as well.
  const double seconds = 4.0;

  // The calibration trial: labeled, the extra points unlabeled.
  SynthOptions synth;
  synth.model = "human41";
  synth.markers = dir.File("extra.yaml");
  ParseMotionKind("mix", &synth.motion);
  synth.duration_s = seconds;
  synth.studio.seed = 7;
  synth.studio.merge_factor = 0;
  synth.labels_path = dir.File("calib.labels.h5");
  synth.threads = 2;
  RunSynth(synth);
  UnlabelMarkers(synth.labels_path, {"HX1", "HX2"});
  const std::string subject = dir.File("subject.yaml");
  const test::CommandResult calibrated =
      test::RunCommand(test::ToolPath("mc-calibrate") + " subject " + test::ModelPath("human41") +
                       " --markers " + markers40 + " --trial " + synth.labels_path + " -o " +
                       subject + " --max-frames 60 --max-iterations 20 --threads 2");
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.err;
  EXPECT_CONTAINS(calibrated.err, "decoy decoy1 on head");
  const Model model = ReadModelFile(subject);
  EXPECT_EQ(model.num_markers(), 40);
  const std::vector<Marker> decoys = ReadModelDecoys(subject, model);
  ASSERT_EQ(decoys.size(), 2u) << test::ReadTextFile(subject);
  for (const Eigen::Vector3d& extra : {kExtraBehindRbhd, kExtraAboveLfhd}) {
    double nearest = 1;
    for (const Marker& d : decoys) {
      EXPECT_EQ(model.link(d.link).name, "head");
      nearest = std::min(nearest, (d.marker_in_link - extra).norm());
    }
    EXPECT_LT(nearest, 0.005) << extra.transpose();
  }

  // Another trial with the extra points; RBHD and LFHD hidden a while.
  synth.labels_path.clear();
  synth.placement = Placement::kMean;
  synth.studio.ghost_point_rate = 0.03;
  synth.studio.seed = 3;
  synth.points_path = dir.File("t.m3d.h5");
  RunSynth(synth);
  const TruthData truth_before = *ReadTruth(dir.File("t.m3d.h5"));
  const auto index = [&](const char* name) {
    for (int m = 0; m < truth_before.num_markers(); ++m)
      if (truth_before.marker_names[m] == name) return m;
    return -1;
  };
  const int rbhd = index("RBHD"), lfhd = index("LFHD"), hx1 = index("HX1"), hx2 = index("HX2");
  ASSERT_TRUE(rbhd >= 0 && lfhd >= 0 && hx1 >= 0 && hx2 >= 0);
  std::set<std::pair<int64_t, int>> hidden;  // marker-frames of RBHD and LFHD
  test::EditTrial(dir.File("t.m3d.h5"), dir.File("t.input.m3d.h5"), 0, [&](int64_t t, int m) {
    const bool hide = (m == rbhd || m == lfhd) && t % 30 >= 10 && t % 30 < 25;
    if (hide) hidden.insert({t, m});
    return !hide;
  });
  const test::LabeledTrial trial = test::LabelAndScore(dir, "t", subject, "");
  const PointsData points = ReadPointsFile(dir.File("t.m3d.h5"));
  const TruthData truth = *ReadTruth(dir.File("t.m3d.h5"));
  int64_t on_extra = 0;
  for (int t = 0; t < trial.labels.num_frames; ++t) {
    for (int m = 0; m < trial.labels.num_markers(); ++m) {
      const int32_t p = trial.labels.point_index[trial.labels.Slot(t, m)];
      if (p < 0) continue;
      const int owner = truth.point_marker[points.Points(t).begin + p];
      on_extra += owner == hx1 || owner == hx2;
    }
  }
  // Without the decoys (--no-decoys) RBHD and LFHD take the extra points in
  // every frame they are hidden and more (138 labels on 120 such
  // marker-frames); with them in one frame (the track check, which knows no
  // decoys, links a hidden marker's track to an extra point's).
  ASSERT_FALSE(hidden.empty());
  EXPECT_LE(on_extra, 0.05 * hidden.size())
      << hidden.size() << " hidden; " << test::Describe(trial.score);
  EXPECT_EQ(trial.labels.num_markers(), 40);
  // The score counts the extra points' frames as unlabeled marker-frames.
  EXPECT_EQ(trial.score.wrong, 0) << test::Describe(trial.score);
}

}  // namespace
}  // namespace mc
