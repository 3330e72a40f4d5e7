#pragma once

// The whole trial's labels while mc-label works on them: per frame and
// marker the point taken (-1 none), flags and confidence, per frame the
// tracking pose and what the tracker said of the frame (its RMS residual).
// The passes (forward, backward, rewind) write whole frames of it.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "formats/stage/labels_file.h"
#include "pipeline/labeling/tracker.h"

namespace mc {

struct TrialLabels {
  TrialLabels(int64_t frames, int markers, int dof)
      : markers(markers),
        dof(dof),
        point_of_marker(frames * markers, -1),
        flags(frames * markers, 0),
        confidence(frames * markers, NAN),
        q(frames * dof, std::numeric_limits<double>::quiet_NaN()),
        rms_residual_m(frames, NAN),
        tracked(frames, 0) {}

  int64_t num_frames() const { return static_cast<int64_t>(tracked.size()); }
  FrameLabelsView View(int64_t t) {
    return {&point_of_marker[t * markers], &flags[t * markers], &confidence[t * markers],
            &q[t * dof]};
  }
  int Labeled(int64_t t) const {
    return static_cast<int>(std::count_if(&point_of_marker[t * markers],
                                          &point_of_marker[(t + 1) * markers],
                                          [](int32_t p) { return p >= 0; }));
  }
  void Clear(int64_t t) {
    std::fill_n(&point_of_marker[t * markers], markers, -1);
    std::fill_n(&flags[t * markers], markers, 0);
    std::fill_n(&confidence[t * markers], markers, NAN);
    std::fill_n(&q[t * dof], dof, std::numeric_limits<double>::quiet_NaN());
    rms_residual_m[t] = NAN;
    tracked[t] = 0;
  }
  // Frame t from a pass's labels (the tracker's output view of one frame).
  void Set(int64_t t, const FrameLabelsView& from, double rms) {
    std::copy_n(from.point_of_marker, markers, &point_of_marker[t * markers]);
    std::copy_n(from.flags, markers, &flags[t * markers]);
    std::copy_n(from.confidence, markers, &confidence[t * markers]);
    std::copy_n(from.q, dof, &q[t * dof]);
    rms_residual_m[t] = static_cast<float>(rms);
    tracked[t] = 1;
  }

  int markers, dof;
  std::vector<int32_t> point_of_marker;
  std::vector<uint8_t> flags;
  std::vector<float> confidence;
  std::vector<double> q;
  std::vector<float> rms_residual_m;  // of the frame's labeled markers; NaN none
  std::vector<uint8_t> tracked;
};

// The re-acquired flags, in forward time (labeled after a gap, having been
// labeled before), recomputed where a later pass changed frames: the
// frames marked in `touched` and the frame after each.
inline void RecomputeReacquiredFlags(const std::vector<uint8_t>& touched, TrialLabels* labels) {
  const int M = labels->markers;
  std::vector<uint8_t> seen(M, 0);
  for (int64_t t = 0; t < labels->num_frames(); ++t) {
    const bool near = touched[t] || (t > 0 && touched[t - 1]);
    for (int m = 0; m < M; ++m) {
      const bool labeled = labels->point_of_marker[t * M + m] >= 0;
      if (near && labeled) {
        const bool gap = t > 0 && labels->point_of_marker[(t - 1) * M + m] < 0;
        uint8_t& flags = labels->flags[t * M + m];
        flags = (gap && seen[m]) ? (flags | kLabelReacquired) : (flags & ~kLabelReacquired);
      }
      if (labeled) seen[m] = 1;
    }
  }
}

}  // namespace mc
