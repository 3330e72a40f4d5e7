#pragma once

// mc-solve --ik-setup: OpenSim's IK settings (formats/opensim/ik_setup.h) as
// the solve's weights, priors and frames.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/kinematics/marker_ik.h"
#include "core/kinematics/model.h"
#include "formats/opensim/ik_setup.h"
#include "formats/stage/labels_file.h"

namespace mc {

// What a setup changes in a solve.
struct IkSetupPlan {
  // Per DOF: the coordinate task's weight, or `motion_prior_weight` for DOF
  // without an applied task (MarkerIkOptions::dof_prior_weight).
  std::vector<double> dof_prior_weight;
  // Per DOF: 1 when a coordinate task holds it at task_value.
  std::vector<char> has_task;
  Eigen::VectorXd task_value;
  int marker_tasks_applied = 0;
  std::vector<std::string> markers_without_task;  // weight 0: OpenSim ignores them
};

// Sets the model's marker weights from the marker tasks (apply false, or no
// task: weight 0, as OpenSim's IK tool uses only the tasks' markers) and
// plans the coordinate tasks. A task naming a marker or coordinate the model
// lacks is an InputError naming the setup file.
IkSetupPlan ApplyIkSetup(const IkSetup& setup, const std::string& setup_path,
                         double motion_prior_weight, Model* model);

// The time of frame t of a trial as OpenSim counts it (OpenSimFrameTime).
double FrameTime(const TrialInfo& trial, int64_t t);

// Keeps the frames whose time lies within the setup's time range (half a
// frame of slack for rounded times). Throws InputError when none is left.
void SelectTimeRange(const IkSetup& setup, const std::string& setup_path, LabelsData* labels);

}  // namespace mc
