// mc-solve's marker IK against Simbody's Assembler, the engine under
// OpenSim's IK tool, on OpenSim's own example: the scaled gait2354 model
// (subject01_simbody.osim, read by formats/opensim), subject01_walk1.trc and
// the pipeline's IK setup (marker weights, coordinate tasks, 0.4-1.6 s).
//
// Both solve the setup's 73 frames in order, warm-started from the previous
// frame (the first from OpenSim's first pose), on one core, with the same
// cost: the weighted marker distances and the coordinate tasks (Simbody: a
// Markers goal and a QValue goal per task, with the tasks' weights;
// track() per frame and updateFromInternalState(), as OpenSim's
// AssemblySolver does). Simbody's model is the same tree (bench/simbody/
// model_to_simbody.h: the knee's spline-coupled translations through a
// FunctionBased mobilizer, as OpenSim builds it; the other coordinates as Pin
// and Slider mobilizers, which are cheaper than OpenSim's FunctionBased
// ones), checked against our forward kinematics before timing. Simbody runs
// at the setup's accuracy (1e-5) and at 1e-6; ours at mc-solve's defaults.
// Times are thread CPU time over `repeats` passes of the trial. The
// Assembler alone is a lower bound of OpenSim's IK tool's time per frame (it
// also reads, interpolates and reports), so the ratio is conservative.
// Debian's Simbody is built without NDEBUG (DESIGN.md 7): 1.3-2x slower than
// a Release build of Simbody; the ratio is against that build.
//
//   build/bin/opensim_ik_bench [data_dir [model.osim trial.trc Setup_IK.xml result.mot [repeats]]]
//   (data_dir default ../shared/data/opensim-gait2354 beside the checkout,
//   the files default to that pipeline's)

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/simbody/model_to_simbody.h"
#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "formats/opensim/ik_setup.h"
#include "formats/opensim/mot_file.h"
#include "formats/opensim/opensim_trial.h"
#include "formats/opensim/osim_model.h"
#include "formats/trc/trc.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;

double ThreadCpuMs() {
  timespec now;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return now.tv_sec * 1e3 + now.tv_nsec * 1e-6;
}

struct Trial {
  Model model;
  std::vector<MarkerPositions> targets;  // per frame of the time range
  std::vector<double> time_s;
  std::vector<int> task_dof;
  std::vector<double> task_weight, task_value;
  Eigen::MatrixXd opensim;  // OpenSim's poses, frames x DOF (rad, m)
};

struct Files {
  std::string osim = "subject01_simbody.osim", trc = "subject01_walk1.trc",
              setup = "subject01_Setup_IK.xml", mot = "subject01_walk1_ik.mot";
};

Trial Load(const std::string& dir, const Files& files) {
  Trial trial;
  trial.model = ReadOsimModel(dir + "/" + files.osim);
  Model& model = trial.model;
  const IkSetup setup = ReadIkSetupFile(dir + "/" + files.setup);
  for (int m = 0; m < model.num_markers(); ++m) model.mutable_marker(m).weight = 0;
  for (const IkMarkerTask& task : setup.marker_tasks) {
    const int m = model.FindMarker(task.name);
    if (m >= 0) model.mutable_marker(m).weight = task.apply ? task.weight : 0;
  }
  for (const IkCoordinateTask& task : setup.coordinate_tasks) {
    if (!task.apply) continue;
    for (int d = 0; d < model.num_dof(); ++d) {
      if (model.dof(d).name != task.name) continue;
      trial.task_dof.push_back(d);
      trial.task_weight.push_back(task.weight);
      trial.task_value.push_back(task.use_default_value ? model.dof(d).default_value : task.value);
    }
  }
  const TrcFile trc = ReadTrcFile(dir + "/" + files.trc);
  const Motion mot = ReadMotFile(dir + "/" + files.mot);
  trial.opensim.resize(static_cast<int>(mot.time_s.size()), model.num_dof());
  for (size_t f = 0; f < mot.time_s.size(); ++f) {
    trial.targets.push_back(TrcMarkers(trc, NearestTrcFrame(trc, mot.time_s[f]), model));
    trial.time_s.push_back(mot.time_s[f]);
    Eigen::VectorXd q;
    MotionRowToPose(mot, static_cast<int>(f), model, &q);
    trial.opensim.row(f) = q.transpose();
  }
  return trial;
}

struct Run {
  double ms_per_frame = 0;
  double max_difference_deg = 0;  // from OpenSim's .mot, rotations
  double max_difference_mm = 0;   // translations
  Eigen::MatrixXd q;
};

void Compare(const Trial& trial, Run* run) {
  for (int f = 0; f < run->q.rows(); ++f) {
    for (int d = 0; d < trial.model.num_dof(); ++d) {
      const double e = std::abs(run->q(f, d) - trial.opensim(f, d));
      if (trial.model.dof(d).rotational) {
        run->max_difference_deg = std::max(run->max_difference_deg, e * 180 / kPi);
      } else {
        run->max_difference_mm = std::max(run->max_difference_mm, e * 1e3);
      }
    }
  }
}

Run RunOurs(const Trial& trial, int repeats) {
  const Model& model = trial.model;
  MarkerIkOptions options;
  options.dof_prior_weight.assign(model.num_dof(), options.prior_rotation_weight);
  for (size_t i = 0; i < trial.task_dof.size(); ++i) {
    options.dof_prior_weight[trial.task_dof[i]] = trial.task_weight[i];
  }
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  Run run;
  run.q.resize(static_cast<int>(trial.targets.size()), model.num_dof());
  Eigen::VectorXd q(model.num_dof()), prior(model.num_dof());
  double total_ms = 0;
  for (int r = 0; r < repeats; ++r) {
    q = trial.opensim.row(0).transpose();
    const double begin = ThreadCpuMs();
    for (size_t f = 0; f < trial.targets.size(); ++f) {
      prior = q;
      for (size_t i = 0; i < trial.task_dof.size(); ++i)
        prior[trial.task_dof[i]] = trial.task_value[i];
      SolveMarkerIk(model, options, trial.targets[f], prior, &q, &workspace, &summary);
      if (r == 0) run.q.row(static_cast<int>(f)) = q.transpose();
    }
    total_ms += ThreadCpuMs() - begin;
  }
  run.ms_per_frame = total_ms / (repeats * trial.targets.size());
  Compare(trial, &run);
  return run;
}

Run RunSimbody(const Trial& trial, SimbodyModel* simbody, double accuracy, int repeats) {
  const Model& model = trial.model;
  Run run;
  run.q.resize(static_cast<int>(trial.targets.size()), model.num_dof());
  double total_ms = 0;
  for (int r = 0; r < repeats; ++r) {
    SimTK::State state = simbody->system().getDefaultState();
    const Eigen::VectorXd start = trial.opensim.row(0).transpose();
    simbody->SetPose(start, &state);
    SimTK::Assembler assembler(simbody->system());
    assembler.setAccuracy(accuracy);
    auto* markers = new SimTK::Markers();  // the assembler adopts it
    simbody->AddMarkers(markers);
    assembler.adoptAssemblyGoal(markers);
    for (size_t i = 0; i < trial.task_dof.size(); ++i) {
      const int link = model.dof(trial.task_dof[i]).link;
      assembler.adoptAssemblyGoal(new SimTK::QValue(simbody->body(link).getMobilizedBodyIndex(),
                                                    SimTK::MobilizerQIndex(0), trial.task_value[i]),
                                  trial.task_weight[i]);
    }
    SimTK::Array_<SimTK::Vec3> observations(model.num_markers());
    auto load = [&](size_t f) {
      for (int m = 0; m < model.num_markers(); ++m) {
        const auto& p = trial.targets[f];
        // The Assembler wants a finite observation; weight 0 or NaN markers
        // (not in the trial) are marked unobserved with NaN, which it skips.
        observations[m] = SimTK::Vec3(p(m, 0), p(m, 1), p(m, 2));
      }
    };
    markers->defineObservationOrder(SimTK::Array_<SimTK::Markers::MarkerIx>());
    load(0);
    markers->moveAllObservations(observations);
    assembler.initialize(state);
    Eigen::VectorXd q = start;
    const double begin = ThreadCpuMs();
    for (size_t f = 0; f < trial.targets.size(); ++f) {
      load(f);
      markers->moveAllObservations(observations);
      if (f == 0) {
        assembler.assemble();
      } else {
        assembler.track(trial.time_s[f]);
      }
      assembler.updateFromInternalState(state);
      if (r == 0) {
        simbody->system().realize(state, SimTK::Stage::Position);
        q = simbody->Pose(state, q);
        run.q.row(static_cast<int>(f)) = q.transpose();
      }
    }
    total_ms += ThreadCpuMs() - begin;
  }
  run.ms_per_frame = total_ms / (repeats * trial.targets.size());
  Compare(trial, &run);
  return run;
}

}  // namespace
}  // namespace mc

int main(int argc, char** argv) {
  const std::string dir =
      argc > 1 ? argv[1] : std::string(MC_SOURCE_DIR) + "/../shared/data/opensim-gait2354";
  mc::Files files;
  if (argc > 5) files = {argv[2], argv[3], argv[4], argv[5]};
  const int repeats = argc > 6 ? std::max(1, std::atoi(argv[6])) : 20;
  const mc::Trial trial = mc::Load(dir, files);
  mc::SimbodyModel simbody(trial.model);
  std::vector<Eigen::VectorXd> poses;
  for (int f = 0; f < trial.opensim.rows(); f += 8)
    poses.push_back(trial.opensim.row(f).transpose());
  const double fk = mc::MaxMarkerDifference(trial.model, &simbody, poses);
  std::printf("%s (%zu frames, %d DOF, %d markers): Simbody FK vs ours %.2g m\n",
              files.osim.c_str(), trial.targets.size(), trial.model.num_dof(),
              trial.model.num_markers(), fk);
  if (!(fk < 1e-9)) {
    std::fprintf(stderr, "Simbody's model disagrees with ours: no timing\n");
    return 1;
  }
  const mc::Run ours = mc::RunOurs(trial, repeats);
  std::printf("%-24s %9s %10s %22s\n", "solver", "ms/frame", "frames/s", "max diff from OpenSim");
  std::printf("%-24s %9.4f %10.0f %12.4f deg %5.3f mm\n", "mc (SolveMarkerIk)", ours.ms_per_frame,
              1e3 / ours.ms_per_frame, ours.max_difference_deg, ours.max_difference_mm);
  for (double accuracy : {1e-5, 1e-6}) {
    const mc::Run run = mc::RunSimbody(trial, &simbody, accuracy, std::max(1, repeats / 4));
    char name[64];
    std::snprintf(name, sizeof(name), "Simbody Assembler %.0e", accuracy);
    std::printf("%-24s %9.4f %10.0f %12.4f deg %5.3f mm   ratio %.0fx\n", name, run.ms_per_frame,
                1e3 / run.ms_per_frame, run.max_difference_deg, run.max_difference_mm,
                run.ms_per_frame / ours.ms_per_frame);
  }
  return 0;
}
