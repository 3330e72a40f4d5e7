#include "formats/opensim/opensim_trial.h"

#include <cmath>
#include <limits>

#include "formats/opensim/osim_model.h"

namespace mc {

int MotionRowToPose(const Motion& motion, int row, const Model& model, Eigen::VectorXd* q) {
  *q = model.DefaultPose();
  int found = 0;
  for (int d = 0; d < model.num_dof(); ++d) {
    const int c = motion.ColumnIndex(model.dof(d).name);
    if (c < 0) continue;
    const bool degrees = motion.in_degrees && model.dof(d).rotational;
    (*q)[d] = motion.values(row, c) * (degrees ? 3.14159265358979323846 / 180 : 1.0);
    ++found;
  }
  return found;
}

int NearestTrcFrame(const TrcFile& trc, double time_s) {
  int best = 0;
  for (int i = 1; i < trc.num_frames(); ++i) {
    if (std::abs(trc.times_s[i] - time_s) < std::abs(trc.times_s[best] - time_s)) best = i;
  }
  return best;
}

MarkerPositions TrcMarkers(const TrcFile& trc, int frame, const Model& model) {
  MarkerPositions out(model.num_markers(), 3);
  out.setConstant(std::numeric_limits<double>::quiet_NaN());
  for (int m = 0; m < model.num_markers(); ++m) {
    for (int t = 0; t < trc.num_markers(); ++t) {
      if (trc.marker_names[t] != model.marker(m).name) continue;
      const double* p = &trc.position[(static_cast<size_t>(frame) * trc.num_markers() + t) * 3];
      out.row(m) = (WorldFromGround() * (Eigen::Vector3d(p[0], p[1], p[2]) * trc.meters_per_unit))
                       .transpose();
    }
  }
  return out;
}

}  // namespace mc
