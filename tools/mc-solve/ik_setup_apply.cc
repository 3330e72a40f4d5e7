#include "tools/mc-solve/ik_setup_apply.h"

#include <cmath>
#include <set>

#include "core/util/error.h"
#include "formats/opensim/osim_model.h"

namespace mc {

IkSetupPlan ApplyIkSetup(const IkSetup& setup, const std::string& setup_path,
                         double motion_prior_weight, Model* model) {
  IkSetupPlan plan;
  const int n = model->num_dof();
  plan.dof_prior_weight.assign(n, motion_prior_weight);
  plan.has_task.assign(n, 0);
  plan.task_value = model->DefaultPose();
  std::set<int> tasked;
  for (const IkMarkerTask& task : setup.marker_tasks) {
    const int m = model->FindMarker(task.name);
    if (m < 0) {
      // OpenSim skips tasks of markers the model lacks, too.
      continue;
    }
    tasked.insert(m);
    model->mutable_marker(m).weight = task.apply ? task.weight : 0.0;
    plan.marker_tasks_applied += task.apply;
  }
  for (int m = 0; m < model->num_markers(); ++m) {
    if (tasked.count(m) == 0) {
      model->mutable_marker(m).weight = 0;
      plan.markers_without_task.push_back(model->marker(m).name);
    }
  }
  for (const IkCoordinateTask& task : setup.coordinate_tasks) {
    int d = 0;
    while (d < n && model->dof(d).name != task.name) ++d;
    if (d == n) {
      throw InputError(setup_path, "IKCoordinateTask '" + task.name + "'",
                       "names a coordinate that model '" + model->name + "' lacks",
                       "use the model's coordinate names (an OpenSim model read from .osim)");
    }
    if (!task.apply) continue;
    plan.dof_prior_weight[d] = task.weight;
    plan.has_task[d] = 1;
    if (!task.use_default_value) plan.task_value[d] = task.value;
  }
  return plan;
}

double FrameTime(const TrialInfo& trial, int64_t t) {
  return OpenSimFrameTime(trial.frame_index[t], trial.frame_rate_hz);
}

void SelectTimeRange(const IkSetup& setup, const std::string& setup_path, LabelsData* labels) {
  if (!std::isfinite(setup.start_time_s) && !std::isfinite(setup.end_time_s)) return;
  if (!(labels->trial.frame_rate_hz > 0)) {
    throw InputError(setup_path, "time_range",
                     "the labels file has no frame rate, so the time range selects nothing",
                     "write the labels file with its frame rate");
  }
  const double slack = 0.5 / labels->trial.frame_rate_hz;
  std::vector<int64_t> keep;
  for (int64_t t = 0; t < labels->num_frames; ++t) {
    const double time = FrameTime(labels->trial, t);
    if (time >= setup.start_time_s - slack && time <= setup.end_time_s + slack) keep.push_back(t);
  }
  if (keep.empty()) {
    throw InputError(setup_path, "time_range", "no frame of the trial lies in the time range",
                     "give a time range within the trial");
  }
  const int markers = labels->num_markers();
  LabelsData out;
  out.trial = labels->trial;
  out.trial.frame_index.clear();
  out.marker_names = labels->marker_names;
  out.num_frames = static_cast<int>(keep.size());
  out.tracking_dof = labels->tracking_dof;
  out.unlabeled_offsets.push_back(0);
  for (const int64_t t : keep) {
    out.trial.frame_index.push_back(labels->trial.frame_index[t]);
    for (int m = 0; m < markers; ++m) {
      const int64_t slot = labels->Slot(t, m);
      for (int k = 0; k < 3; ++k) out.position.push_back(labels->position[3 * slot + k]);
      out.confidence.push_back(labels->confidence[slot]);
      out.flags.push_back(labels->flags[slot]);
      out.point_index.push_back(labels->point_index[slot]);
    }
    const IndexRange unlabeled = labels->Unlabeled(t);
    for (int64_t u = unlabeled.begin; u < unlabeled.end; ++u) {
      out.unlabeled_position.push_back(labels->unlabeled_position[u]);
    }
    out.unlabeled_offsets.push_back(static_cast<int64_t>(out.unlabeled_position.size()));
    for (int d = 0; d < labels->tracking_dof; ++d) {
      out.tracking_pose.push_back(labels->tracking_pose[t * labels->tracking_dof + d]);
    }
  }
  *labels = std::move(out);
}

}  // namespace mc
