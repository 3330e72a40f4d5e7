#pragma once

// A small synthetic trial of the virtual studio for the report tests: the
// centroids, points, labels and pose files of `seconds` of the 41-DOF subject
// with 40 markers in the 10-camera studio (30 Hz).

#include <string>

#include "tests/support/test_support.h"
#include "tools/mc-synth/synth.h"

namespace mc::test {

struct ReportTrial {
  std::string c2d, m3d, labels, pose;
};

inline ReportTrial SynthesizeReportTrial(const TempDir& dir, const std::string& name,
                                         double seconds, double label_noise_m = 0.002) {
  ReportTrial trial{dir.File(name + ".c2d.h5"), dir.File(name + ".m3d.h5"),
                    dir.File(name + ".labels.h5"), dir.File(name + ".pose.h5")};
  SynthOptions synth;
  synth.duration_s = seconds;
  synth.studio.seed = 3;
  synth.studio.centroid_noise_px = 0.3;
  synth.studio.ghost_rate = 0.03;
  synth.studio.ghost_point_rate = 0.05;
  synth.studio.label_noise_m = label_noise_m;
  synth.centroids_path = trial.c2d;
  synth.points_path = trial.m3d;
  synth.labels_path = trial.labels;
  synth.pose_path = trial.pose;
  RunSynth(synth);
  return trial;
}

}  // namespace mc::test
