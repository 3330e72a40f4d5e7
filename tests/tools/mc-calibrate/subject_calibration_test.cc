// mc-calibrate subject in-process: a perturbed template (marker offsets up to
// +-3 cm, segment lengths +-10 %) fitted to a synthetic range-of-motion
// trial of the true model with 1 mm noise recovers offsets and lengths; the
// scale Jacobian matches finite differences; unobservable segments are
// reported; bad input is refused with clear errors.

#include "pipeline/subject/subject_calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/model.h"
#include "formats/subject/model_file.h"
#include "pipeline/subject/subject_bundle.h"
#include "pipeline/subject/subject_frames.h"
#include "pipeline/subject/subject_gauge.h"
#include "pipeline/subject/subject_segments.h"
#include "pipeline/subject/subject_template.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"
#include "tests/tools/mc-calibrate/perturbed_template.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;

Model Human41() { return ReadModelFile((test::SourceDir() / "models" / "human41.yaml").string()); }

// A range-of-motion trial: every joint coordinate swings through a good part
// of its range (sinusoids of seeded frequency and phase, clamped to the
// limits) while the subject turns once on the spot; 30 fps.
Eigen::MatrixXd RangeOfMotion(const Model& model, double duration_s, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> frequency(0.15, 0.6), phase(0, 2 * kPi);
  const int frames = static_cast<int>(duration_s * 30);
  const int root = model.link(0).num_dof;
  std::vector<double> f(model.num_dof()), p(model.num_dof());
  for (int k = 0; k < model.num_dof(); ++k) {
    f[k] = frequency(rng);
    p[k] = phase(rng);
  }
  Eigen::MatrixXd motion(frames, model.num_dof());
  for (int t = 0; t < frames; ++t) {
    const double time = t / 30.0;
    Eigen::VectorXd q = model.DefaultPose();
    q[0] = 0.3 * std::sin(2 * kPi * 0.1 * time);
    q[1] = 0.3 * std::cos(2 * kPi * 0.1 * time);
    q[5] = 2 * kPi * time / duration_s;  // one turn about z
    for (int k = root; k < model.num_dof(); ++k) {
      const Dof& dof = model.dof(k);
      double centre = dof.default_value, amplitude = 0.6;
      if (std::isfinite(dof.lower) && std::isfinite(dof.upper)) {
        centre = 0.5 * (dof.lower + dof.upper);
        amplitude = std::min(0.6, 0.45 * (dof.upper - dof.lower));
      }
      q[k] = centre + amplitude * std::sin(2 * kPi * f[k] * time + p[k]);
    }
    ClampToLimits(model, &q);
    motion.row(t) = q.transpose();
  }
  return motion;
}

TrialMarkers Observe(const Model& model, const Eigen::MatrixXd& motion, double noise_m,
                     uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, noise_m);
  TrialMarkers trial;
  trial.path = "synthetic.labels.h5";
  trial.num_frames = static_cast<int>(motion.rows());
  trial.num_markers = model.num_markers();
  trial.positions.resize(static_cast<int64_t>(trial.num_frames) * model.num_markers(), 3);
  KinematicsData data(model);
  for (int t = 0; t < trial.num_frames; ++t) {
    ForwardKinematics(model, motion.row(t).transpose(), &data);
    for (int m = 0; m < model.num_markers(); ++m) {
      trial.positions.row(static_cast<int64_t>(t) * model.num_markers() + m) =
          (data.marker_in_world[m] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)))
              .transpose();
    }
  }
  return trial;
}

// The truth's template: segments +-10 %, markers up to 3 cm per axis (fixed
// joints' segments kept: the test checks that the report says so).
SubjectTemplate Perturb(const Model& truth, uint64_t seed) {
  return test::PerturbedTemplate(truth, seed, 0.1, 0.03);
}

TEST(SubjectSegments, ScaleJacobianMatchesFiniteDifferences) {
  const Model base = Human41();
  for (bool symmetric : {false, true}) {
    const SegmentScales segments = MakeSegmentScales(base, symmetric);
    ASSERT_GT(segments.num_scales(), 10);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.9, 1.1);
    std::vector<double> scales(segments.num_scales());
    for (double& s : scales) s = u(rng);
    Model model = base;
    ApplySegmentScales(base, segments, scales, &model);
    const Eigen::VectorXd q = RangeOfMotion(base, 1.0, 5).row(17).transpose();
    KinematicsData data(model), moved(model);
    ForwardKinematics(model, q, &data);
    for (int m = 0; m < base.num_markers(); ++m) {
      const Eigen::Matrix<double, 3, Eigen::Dynamic> j =
          MarkerScaleJacobian(base, segments, data, m);
      for (int s = 0; s < segments.num_scales(); ++s) {
        const double h = 1e-6;
        std::vector<double> plus = scales, minus = scales;
        plus[s] += h;
        minus[s] -= h;
        Model a = base, b = base;
        ApplySegmentScales(base, segments, plus, &a);
        ApplySegmentScales(base, segments, minus, &b);
        KinematicsData da(a), db(b);
        ForwardKinematics(a, q, &da);
        ForwardKinematics(b, q, &db);
        const Eigen::Vector3d numeric = (da.marker_in_world[m] - db.marker_in_world[m]) / (2 * h);
        EXPECT_LT((numeric - j.col(s)).norm(), 1e-7)
            << base.marker(m).name << " / " << segments.scale_names[s];
      }
    }
  }
}

// The marker term's Jacobian as Ceres assembles it (poses in tangent
// increments, offsets, the scales of each marker's chain) against central
// differences of the same residuals, at a state away from the solution:
// scales, offsets and poses all off, so no column is trivially zero.
TEST(SubjectBundle, MarkerTermJacobianThroughCeresMatchesCentralDifferences) {
  const Model base = Human41();
  const SegmentScales segments = MakeSegmentScales(base, /*symmetric=*/true);
  const Eigen::MatrixXd motion = RangeOfMotion(base, 1.0, 21);
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1, 1);
  SubjectBundleProblem problem;
  problem.base = &base;
  problem.segments = &segments;
  SubjectBundleState state;
  for (double& s : state.scales = std::vector<double>(segments.num_scales())) s = 1 + 0.1 * u(rng);
  for (int m = 0; m < base.num_markers(); ++m) {
    const Eigen::Vector3d offset = base.marker(m).marker_in_link;
    state.offsets.push_back(offset + 0.02 * Eigen::Vector3d(u(rng), u(rng), u(rng)));
    problem.offset_priors.push_back(offset);
    problem.offset_prior_sigma_m.push_back(0.01);
  }
  KinematicsData data(base);
  for (int frame : {3, 14, 26}) {
    const Eigen::VectorXd q = motion.row(frame).transpose();
    ForwardKinematics(base, q, &data);
    MarkerPositions targets(base.num_markers(), 3);
    for (int m = 0; m < base.num_markers(); ++m) targets.row(m) = data.marker_in_world[m];
    targets.row(frame % base.num_markers()).setConstant(NAN);  // an unseen marker
    problem.targets.push_back(targets);
    problem.pose_priors.push_back(q);
    Eigen::VectorXd delta(base.num_dof());
    for (int k = 0; k < base.num_dof(); ++k) delta[k] = 0.05 * u(rng);
    state.poses.push_back(Integrate(base, q, delta));
  }
  const SubjectBundleOptions options;
  const SubjectBundleEvaluation at = EvaluateSubjectBundleMarkers(problem, options, state);
  const int num_dof = base.num_dof(), num_frames = 3;
  ASSERT_EQ(at.residuals.size(), 3 * (num_frames * base.num_markers() - num_frames));
  ASSERT_EQ(at.jacobian.cols(),
            num_frames * num_dof + 3 * base.num_markers() + segments.num_scales());

  // One column: the state stepped by +-h along it.
  auto stepped = [&](int column, double h) {
    SubjectBundleState s = state;
    if (column < num_frames * num_dof) {
      Eigen::VectorXd delta = Eigen::VectorXd::Zero(num_dof);
      delta[column % num_dof] = h;
      s.poses[column / num_dof] = Integrate(base, state.poses[column / num_dof], delta);
    } else if (column < num_frames * num_dof + 3 * base.num_markers()) {
      const int c = column - num_frames * num_dof;
      s.offsets[c / 3][c % 3] += h;
    } else {
      s.scales[column - num_frames * num_dof - 3 * base.num_markers()] += h;
    }
    return EvaluateSubjectBundleMarkers(problem, options, s).residuals;
  };
  const double h = 1e-6;
  double worst = 0;
  int nonzero_columns = 0;
  for (int column = 0; column < at.jacobian.cols(); ++column) {
    const Eigen::VectorXd numeric = (stepped(column, h) - stepped(column, -h)) / (2 * h);
    const double error = (numeric - at.jacobian.col(column)).lpNorm<Eigen::Infinity>();
    worst = std::max(worst, error);
    EXPECT_LT(error, 1e-5 * (1 + numeric.lpNorm<Eigen::Infinity>())) << "column " << column;
    if (numeric.lpNorm<Eigen::Infinity>() > 1e-3) ++nonzero_columns;
  }
  // Residuals are in marker sigmas (5 mm): entries of order 1 / 0.005.
  std::fprintf(stderr, "worst column error %.3g over %d columns (%d non-zero)\n", worst,
               static_cast<int>(at.jacobian.cols()), nonzero_columns);
  EXPECT_GT(nonzero_columns, num_frames * (num_dof - 6) + 3 * (base.num_markers() - 5));
}

// Coordinates no marker moves (here the wrists, their finger markers unused)
// are left out of the solver's tangent space: the marker terms' Jacobian is
// the full model's for the other markers, column for column, and the solve
// leaves those coordinates at their start.
TEST(SubjectBundle, CoordinatesNoMarkerMovesStayAtTheirStart) {
  const Model full = Human41();
  Model base = full;
  std::vector<char> hand(base.num_markers(), 0);
  for (int m = 0; m < base.num_markers(); ++m) {
    if (base.link(base.marker(m).link).name.find("wrist") == std::string::npos) continue;
    hand[m] = 1;
    base.mutable_marker(m).weight = 0;
  }
  ASSERT_GT(std::count(hand.begin(), hand.end(), 1), 0);
  const SegmentScales segments = MakeSegmentScales(base, /*symmetric=*/false);
  const Eigen::MatrixXd motion = RangeOfMotion(base, 1.0, 5);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  SubjectBundleProblem problem;
  problem.base = &base;
  problem.segments = &segments;
  SubjectBundleState state;
  state.scales.assign(segments.num_scales(), 1.02);
  for (int m = 0; m < base.num_markers(); ++m) {
    state.offsets.push_back(base.marker(m).marker_in_link + Eigen::Vector3d(0.01, -0.01, 0.005));
    problem.offset_priors.push_back(base.marker(m).marker_in_link);
    problem.offset_prior_sigma_m.push_back(0.05);
  }
  KinematicsData data(base);
  for (int frame : {2, 17}) {
    const Eigen::VectorXd q = motion.row(frame).transpose();
    ForwardKinematics(base, q, &data);
    MarkerPositions targets(base.num_markers(), 3);
    for (int m = 0; m < base.num_markers(); ++m) targets.row(m) = data.marker_in_world[m];
    problem.targets.push_back(targets);
    problem.pose_priors.push_back(q);
    Eigen::VectorXd delta(base.num_dof());
    for (int k = 0; k < base.num_dof(); ++k) delta[k] = 0.03 * u(rng);
    state.poses.push_back(Integrate(base, q, delta));
  }
  SubjectBundleProblem full_problem = problem;
  full_problem.base = &full;
  const SubjectBundleOptions options;
  const SubjectBundleEvaluation reduced = EvaluateSubjectBundleMarkers(problem, options, state);
  const SubjectBundleEvaluation all = EvaluateSubjectBundleMarkers(full_problem, options, state);
  std::vector<int> rows;  // the full evaluation's rows of the markers used
  for (size_t f = 0, row = 0; f < problem.targets.size(); ++f) {
    for (int m = 0; m < base.num_markers(); ++m, row += 3) {
      if (hand[m]) continue;
      for (int k = 0; k < 3; ++k) rows.push_back(static_cast<int>(row) + k);
    }
  }
  ASSERT_EQ(reduced.jacobian.rows(), static_cast<int>(rows.size()));
  ASSERT_EQ(reduced.jacobian.cols(), all.jacobian.cols());
  std::vector<char> moved(base.num_dof(), 0);
  for (int m = 0; m < base.num_markers(); ++m) {
    if (hand[m]) continue;
    for (int d : base.LinkSupport(base.marker(m).link)) moved[d] = 1;
  }
  const int unmoved = static_cast<int>(std::count(moved.begin(), moved.end(), 0));
  EXPECT_GT(unmoved, 0) << "the finger markers unused leave the wrists unmoved";
  for (size_t r = 0; r < rows.size(); ++r) {
    EXPECT_LT((reduced.jacobian.row(r) - all.jacobian.row(rows[r])).lpNorm<Eigen::Infinity>(), 1e-9)
        << "row " << r;
  }
  SubjectBundleState solved = state;
  SolveSubjectBundle(problem, options, &solved);
  for (size_t f = 0; f < solved.poses.size(); ++f) {
    for (int d = 0; d < base.num_dof(); ++d) {
      if (!moved[d]) {
        EXPECT_EQ(solved.poses[f][d], state.poses[f][d]) << "frame " << f << " dof " << d;
      }
    }
    EXPECT_GT((solved.poses[f] - state.poses[f]).norm(), 1e-3) << "the other coordinates move";
  }
}

// The joint limits bound the fitted poses (softly): markers that only a
// pose past a limit fits (here an elbow bent 20 degrees backwards, its limit
// -5) are fitted as far as the limit allows, so that the calibrated model is
// one the IK and the labeler, which keep the limits, can follow; with
// limit_sigma 0 the pose goes past the limit.
TEST(SubjectBundle, FittedPosesKeepTheJointLimits) {
  const Model base = Human41();
  int elbow = -1;
  for (int d = 0; d < base.num_dof(); ++d) {
    if (base.dof(d).name == "elbow_l.angle") elbow = d;
  }
  ASSERT_GE(elbow, 0);
  const double lower = base.dof(elbow).lower;
  ASSERT_TRUE(std::isfinite(lower));
  const SegmentScales segments = MakeSegmentScales(base, /*symmetric=*/false);
  SubjectBundleProblem problem;
  problem.base = &base;
  problem.segments = &segments;
  SubjectBundleState start;
  start.scales.assign(segments.num_scales(), 1.0);
  for (int m = 0; m < base.num_markers(); ++m) {
    start.offsets.push_back(base.marker(m).marker_in_link);
    problem.offset_priors.push_back(base.marker(m).marker_in_link);
    problem.offset_prior_sigma_m.push_back(1e-4);  // the markers held: the pose must explain
  }
  Eigen::VectorXd past = base.DefaultPose();
  past[elbow] = lower - 0.26;  // 15 degrees past the limit
  KinematicsData data(base);
  ForwardKinematics(base, past, &data);
  MarkerPositions targets(base.num_markers(), 3);
  for (int m = 0; m < base.num_markers(); ++m) targets.row(m) = data.marker_in_world[m];
  problem.targets.push_back(targets);
  Eigen::VectorXd at_limit = past;
  at_limit[elbow] = lower;
  problem.pose_priors.push_back(at_limit);
  start.poses.push_back(at_limit);
  SubjectBundleOptions options;
  SubjectBundleState bounded = start, free = start;
  ASSERT_GT(options.limit_sigma, 0) << "the limits bound the poses by default";
  SolveSubjectBundle(problem, options, &bounded);
  options.limit_sigma = 0;
  SolveSubjectBundle(problem, options, &free);
  std::fprintf(stderr, "elbow %.3f rad, limit %.3f: bounded %.3f, free %.3f\n", past[elbow], lower,
               bounded.poses[0][elbow], free.poses[0][elbow]);
  EXPECT_GT(bounded.poses[0][elbow], lower - 0.05);
  EXPECT_LT(free.poses[0][elbow], lower - 0.2);
  SubjectCalibrationOptions calibration;
  calibration.bundle.limit_sigma = -0.01;
  EXPECT_THROW(calibration.Validate(), UsageError);
}

TEST(SubjectSegments, SymmetricScalesPairLeftAndRight) {
  const Model base = Human41();
  EXPECT_EQ(MirrorLinkName(base, "knee_l"), "knee_r");
  EXPECT_EQ(MirrorLinkName(base, "pelvis"), "");
  const SegmentScales free = MakeSegmentScales(base, false);
  const SegmentScales paired = MakeSegmentScales(base, true);
  EXPECT_EQ(free.link_scale[base.FindLink("knee_l")] == free.link_scale[base.FindLink("knee_r")],
            false);
  EXPECT_EQ(paired.link_scale[base.FindLink("knee_l")], paired.link_scale[base.FindLink("knee_r")]);
  EXPECT_LT(paired.num_scales(), free.num_scales());
  EXPECT_EQ(free.link_scale[0], -1);  // the root has no segment to scale
}

struct Recovery {
  // Offsets against the truth: the markers the report calls determined; the
  // markers on link frames that can turn unseen, once each such frame is
  // turned within its unobservable axes onto the truth (subject_gauge.h); a
  // marker alone on such a frame, whose direction the joint angles can also
  // absorb: its distance from the joint centre.
  double offset_rms_m = 0;
  int determined = 0;
  double aligned_offset_rms_m = 0;
  double single_distance_max_m = 0;
  double worst_length_error = 0;
  std::string worst_length;
};

// The rotation about `axes` (1 or 3 of them) that best turns `from` onto `to`.
Eigen::Matrix3d BestTurn(const Eigen::Matrix<double, 3, Eigen::Dynamic>& axes,
                         const std::vector<Eigen::Vector3d>& from,
                         const std::vector<Eigen::Vector3d>& to) {
  if (axes.cols() == 3) {
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < from.size(); ++i) covariance += from[i] * to[i].transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d fix = Eigen::Matrix3d::Identity();
    fix(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
    return svd.matrixV() * fix * svd.matrixU().transpose();
  }
  const Eigen::Vector3d a = axes.col(0);
  double sine = 0, cosine = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    const Eigen::Vector3d p = from[i] - a * a.dot(from[i]), q = to[i] - a * a.dot(to[i]);
    sine += a.dot(p.cross(q));
    cosine += p.dot(q);
  }
  return Eigen::AngleAxisd(std::atan2(sine, cosine), a).toRotationMatrix();
}

Recovery Compare(const Model& truth, const SubjectCalibrationResult& result) {
  Recovery r;
  const std::vector<LinkGauge> true_gauges = UnobservableLinkRotations(truth);
  const std::vector<LinkGauge> gauges = UnobservableLinkRotations(result.model);
  double sum = 0;
  std::vector<std::vector<int>> by_frame(truth.num_links());
  for (int m = 0; m < truth.num_markers(); ++m) {
    const int link = truth.marker(m).link;
    const double e =
        (result.model.marker(m).marker_in_link - truth.marker(m).marker_in_link).norm();
    if (std::getenv("MC_SUBJECT_TEST_VERBOSE")) {
      std::fprintf(stderr, "%s %.2f mm\n", truth.marker(m).name.c_str(), 1e3 * e);
    }
    if (result.summary.markers[m].determined) {
      sum += e * e;
      ++r.determined;
    }
    if (gauges[link].axes.cols() > 0) by_frame[gauges[link].frame_link].push_back(m);
  }
  r.offset_rms_m = std::sqrt(sum / std::max(1, r.determined));
  double aligned_sum = 0;
  int aligned = 0;
  for (int frame = 0; frame < truth.num_links(); ++frame) {
    if (by_frame[frame].empty()) continue;
    std::vector<Eigen::Vector3d> from, to;
    for (int m : by_frame[frame]) {
      const int link = truth.marker(m).link;
      from.push_back(gauges[link].frame_from_link * result.model.marker(m).marker_in_link);
      to.push_back(true_gauges[link].frame_from_link * truth.marker(m).marker_in_link);
    }
    if (from.size() == 1) {
      r.single_distance_max_m =
          std::max(r.single_distance_max_m, std::abs(from[0].norm() - to[0].norm()));
      continue;
    }
    const Eigen::Matrix3d turn =
        BestTurn(gauges[truth.marker(by_frame[frame][0]).link].axes, from, to);
    for (size_t i = 0; i < from.size(); ++i) {
      aligned_sum += (turn * from[i] - to[i]).squaredNorm();
      ++aligned;
    }
  }
  r.aligned_offset_rms_m = std::sqrt(aligned_sum / std::max(1, aligned));
  for (const SegmentResult& s : result.summary.segments) {
    if (!s.determined) continue;
    const double true_length =
        truth.link(truth.FindLink(s.link)).parent_from_joint.translation.norm();
    const double error = std::abs(s.length_m / true_length - 1);
    if (error > r.worst_length_error) {
      r.worst_length_error = error;
      r.worst_length = s.link;
    }
  }
  return r;
}

TEST(SubjectCalibration, RecoversOffsetsAndLengthsFromARangeOfMotionTrial) {
  const Model truth = Human41();
  const SubjectTemplate subject_template = Perturb(truth, 11);
  const std::vector<TrialMarkers> trials = {
      Observe(truth, RangeOfMotion(truth, 10.0, 7), 0.001, 13)};
  SubjectCalibrationOptions options;
  options.bundle.threads = 2;
  const SubjectCalibrationResult result = CalibrateSubject(subject_template, trials, options);
  std::fprintf(stderr, "%s\n", result.summary.Report().c_str());

  // The template starts far off; the calibrated model fits to the noise.
  EXPECT_GT(result.summary.template_rms_m, 0.01);
  EXPECT_LT(result.summary.calibration_rms_m, 0.0016);  // 3D noise: 1.73 mm RMS before the fit
  EXPECT_LT(result.summary.all_frames_rms_m, 0.0025);   // IK with joint limits and a motion prior
  EXPECT_EQ(result.summary.frames_used, options.max_frames);

  const Recovery r = Compare(truth, result);
  std::fprintf(stderr,
               "offsets: %.3f mm RMS from the truth over the %d determined markers; %.3f mm RMS "
               "over the markers on frames that turn unseen, once turned onto the truth; "
               "single such markers' distance to their joint within %.3f mm; lengths: worst "
               "%.3f %% (%s)\n",
               1e3 * r.offset_rms_m, r.determined, 1e3 * r.aligned_offset_rms_m,
               1e3 * r.single_distance_max_m, 100 * r.worst_length_error, r.worst_length.c_str());
  EXPECT_LT(r.offset_rms_m, 0.002);  // target: 2 mm RMS
  EXPECT_GE(r.determined, 26);       // 40 less 14 on the head, spine, hands and feet
  EXPECT_LT(r.aligned_offset_rms_m, 0.002);
  EXPECT_LT(r.single_distance_max_m, 0.002);
  EXPECT_LT(r.worst_length_error, 0.01);  // target: 1 %

  // Every moving joint's segment is determined; the fixed head and toes are
  // not (a rigid attachment's place is unobservable). Markers are
  // undetermined exactly where their link frame can turn unseen.
  for (const SegmentResult& s : result.summary.segments) {
    const Link& link = truth.link(truth.FindLink(s.link));
    EXPECT_EQ(s.determined, link.joint.type != JointType::kFixed) << s.link;
  }
  for (const MarkerResult& m : result.summary.markers) {
    EXPECT_EQ(m.determined, m.unobservable_turn.empty()) << m.name;
  }
  // The written model reads back as the same model.
  const Model reread = ParseModelYaml(ModelToYaml(result.model), "calibrated.yaml");
  EXPECT_EQ(reread.num_markers(), truth.num_markers());
  EXPECT_EQ(reread.num_dof(), truth.num_dof());
}

// Six markers without an offset (a links-only set): the data place them.
void LeaveSixOffsetsOut(SubjectTemplate* subject_template) {
  for (const char* name : {"LFRM", "RFRM", "LKNE", "RSHN", "T10", "LFHD"}) {
    const int m = subject_template->model.FindMarker(name);
    subject_template->model.mutable_marker(m).marker_in_link.setZero();
    subject_template->offset_known[m] = 0;
  }
}

TEST(SubjectCalibration, PlacesMarkersWhoseOffsetTheMarkerSetLeavesOut) {
  const Model truth = Human41();
  SubjectTemplate subject_template = Perturb(truth, 21);
  LeaveSixOffsetsOut(&subject_template);
  const std::vector<TrialMarkers> trials = {
      Observe(truth, RangeOfMotion(truth, 6.0, 8), 0.001, 14)};
  SubjectCalibrationOptions options;
  options.bundle.threads = 2;
  options.max_frames = 120;
  const SubjectCalibrationResult result = CalibrateSubject(subject_template, trials, options);
  const Recovery r = Compare(truth, result);
  EXPECT_LT(r.offset_rms_m, 0.002);
  EXPECT_LT(r.aligned_offset_rms_m, 0.003);
  EXPECT_LT(result.summary.calibration_rms_m, 0.0016);
}

int DofIndex(const Model& model, const std::string& name) {
  for (int d = 0; d < model.num_dof(); ++d) {
    if (model.dof(d).name == name) return d;
  }
  return -1;
}

// A subject whose elbow flexes through more range than the template allows
// (template -5 to 40 degrees, the trial 38 to 107): with a links-only set
// the fitted poses are bound by the limits, so the calibration widens the
// limits the motion presses, only on that arm, in the written model too.
TEST(SubjectCalibration, WidensAJointLimitTheTrialPressesAgainst) {
  const Model truth = Human41();
  SubjectTemplate subject_template = Perturb(truth, 31);
  LeaveSixOffsetsOut(&subject_template);
  const int elbow = DofIndex(truth, "elbow_l.angle");
  ASSERT_GE(elbow, 0);
  const double tight = 40 * kPi / 180;
  subject_template.model.mutable_dof(elbow).upper = tight;
  const Eigen::MatrixXd motion = RangeOfMotion(truth, test::kSanitized ? 2.0 : 4.0, 8);
  const double motion_range = motion.col(elbow).maxCoeff() - motion.col(elbow).minCoeff();
  ASSERT_GT(motion_range, tight - truth.dof(elbow).lower + 0.2)
      << "the trial must need more elbow range than the template has";
  const std::vector<TrialMarkers> trials = {Observe(truth, motion, 0.001, 14)};
  SubjectCalibrationOptions options;
  options.bundle.threads = 2;
  options.max_frames = test::kSanitized ? 30 : 80;
  const SubjectCalibrationResult result = CalibrateSubject(subject_template, trials, options);
  std::fprintf(stderr, "%s\n", result.summary.Report().c_str());

  // The forearm's markers may turn about the hinge (a links-only set lets
  // the fit choose that frame), so the calibrated elbow angle is the truth's
  // less a constant: the widened range must cover the motion's range.
  const Dof& calibrated_elbow = result.model.dof(elbow);
  EXPECT_GE(calibrated_elbow.upper - calibrated_elbow.lower, motion_range);
  EXPECT_LT(calibrated_elbow.upper - calibrated_elbow.lower, motion_range + 0.5);
  bool widened_elbow = false;
  for (const WidenedLimit& w : result.summary.widened_limits) {
    EXPECT_TRUE(w.coordinate.starts_with("elbow_l.") || w.coordinate.starts_with("wrist_l.") ||
                w.coordinate.starts_with("shoulder_l."))
        << w.coordinate << " widened, away from the elbow the motion presses";
    const int d = DofIndex(result.model, w.coordinate);
    ASSERT_GE(d, 0) << w.coordinate;
    EXPECT_EQ(w.upper ? result.model.dof(d).upper : result.model.dof(d).lower, w.limit);
    EXPECT_GE(w.frames, options.widen_limits.min_frames);
    EXPECT_LE(w.rms_widened_m, (1 - options.widen_limits.min_improvement) * w.rms_at_limit_m);
    widened_elbow |= d == elbow;
  }
  EXPECT_TRUE(widened_elbow);
  EXPECT_LT(result.summary.all_frames_rms_m, 0.0025);
  // The written model carries the widened limits.
  const Model reread = ParseModelYaml(ModelToYaml(result.model), "calibrated.yaml");
  EXPECT_NEAR(reread.dof(elbow).upper, calibrated_elbow.upper, 1e-6);
  EXPECT_NEAR(reread.dof(elbow).lower, calibrated_elbow.lower, 1e-6);

  options.widen_limits.min_improvement = 1.5;
  EXPECT_THROW(options.Validate(), UsageError);
  options.widen_limits.min_improvement = LimitWideningOptions().min_improvement;
  if (test::kSanitized) return;  // the second calibration below: Release only

  // --keep-limits: the limits stay, and the frames past them fit worse.
  options.widen_limits.enabled = false;
  const SubjectCalibrationResult kept = CalibrateSubject(subject_template, trials, options);
  EXPECT_TRUE(kept.summary.widened_limits.empty());
  EXPECT_EQ(kept.model.dof(elbow).upper, tight);
  std::fprintf(stderr, "all frames RMS: %.2f mm widened, %.2f mm kept\n",
               1e3 * result.summary.all_frames_rms_m, 1e3 * kept.summary.all_frames_rms_m);
  EXPECT_GT(kept.summary.all_frames_rms_m, result.summary.all_frames_rms_m);
}

// nick_squat's case (tests/e2e/label_real): a links-only forearm and hand
// (every marker below the elbow placed by the data), the elbow held near its
// limit through the trial, the template off by the issue's +-15 % and +-4 cm.
// Bounded by the limits from the IK's start the joint fit crawls (the
// data-placed offsets and the elbow angles must turn together along the
// limit); the fit that starts free and is bounded after gets further in the
// same iterations and is the one kept. Measured (seeds 41, both arm holds):
// all frames 2.2-2.6 mm kept, 3.1-3.6 mm bounded from the start.
TEST(SubjectCalibration, AFitStartedFreeOfTheLimitsIsKeptWhereItGetsFurther) {
  const Model truth = Human41();
  SubjectTemplate subject_template = test::PerturbedTemplate(truth, 41, 0.15, 0.04);
  LeaveSixOffsetsOut(&subject_template);
  for (const char* name : {"RFRM", "RWRA", "RWRB", "RFIN", "LWRA", "LWRB", "LFIN"}) {
    const int m = subject_template.model.FindMarker(name);
    subject_template.model.mutable_marker(m).marker_in_link.setZero();
    subject_template.offset_known[m] = 0;
  }
  Eigen::MatrixXd motion = RangeOfMotion(truth, test::kSanitized ? 2.0 : 4.0, 42);
  const int elbow = DofIndex(truth, "elbow_r.angle");
  ASSERT_GE(elbow, 0);
  for (int t = 0; t < motion.rows(); ++t) {  // nearly straight, 0.03 rad from the limit
    motion(t, elbow) = truth.dof(elbow).lower + 0.03 + 0.02 * std::sin(0.1 * t);
  }
  const std::vector<TrialMarkers> trials = {Observe(truth, motion, 0.001, 14)};
  SubjectCalibrationOptions options;
  options.bundle.threads = 2;
  options.max_frames = test::kSanitized ? 30 : 60;
  options.bundle.max_iterations = 20;  // devset.sh's budget
  const SubjectCalibrationResult result = CalibrateSubject(subject_template, trials, options);
  const std::string report = result.summary.Report();
  std::fprintf(stderr, "%s\n", report.c_str());

  EXPECT_GT(result.summary.free_stage.iterations, 0);
  EXPECT_TRUE(result.summary.free_stage_kept);
  EXPECT_LT(result.summary.bundle.final_cost, result.summary.bounded_from_start.final_cost);
  EXPECT_NE(report.find("first without the bound"), std::string::npos);
  EXPECT_NE(result.summary.Json().find("\"free_stage_kept\": true"), std::string::npos);
  if (test::kSanitized) return;  // the accuracy: Release only
  EXPECT_LT(result.summary.all_frames_rms_m,
            0.0027);  // 3D noise 1.73 mm; bounded from the start 3.1
  EXPECT_LT(result.summary.calibration_rms_m, 0.0027);

  // A screen shorter than the budget: the second fit stops at it (behind
  // the first fit there, not kept) or goes on to the whole budget.
  options.free_stage_screen_iterations = 10;
  const SubjectCalibrationResult screened = CalibrateSubject(subject_template, trials, options);
  EXPECT_LE(screened.summary.free_stage.iterations, 5 + 1);  // Ceres counts the start
  EXPECT_EQ(screened.summary.bounded_from_start.final_cost,
            result.summary.bounded_from_start.final_cost);
  EXPECT_LE(screened.summary.bundle.final_cost, screened.summary.bounded_from_start.final_cost);
  if (screened.summary.free_stage_screened) {
    EXPECT_FALSE(screened.summary.free_stage_kept);
    EXPECT_LE(screened.summary.free_stage_rest.iterations, 5 + 1);
  } else {
    EXPECT_GT(screened.summary.free_stage_rest.iterations, 5 + 1);
  }

  options.free_stage_screen_iterations = 1;
  EXPECT_THROW(options.Validate(), UsageError);
  options.free_stage_screen_iterations = 20;
  options.free_stage_fraction = 1;
  EXPECT_THROW(options.Validate(), UsageError);
}

TEST(SubjectCalibration, AStaticTrialLeavesTheLengthsUndetermined) {
  const Model truth = Human41();
  const SubjectTemplate subject_template = Perturb(truth, 31);
  Eigen::MatrixXd still = RangeOfMotion(truth, 2.0, 9);
  for (int t = 1; t < still.rows(); ++t) still.row(t) = still.row(0);
  const std::vector<TrialMarkers> trials = {Observe(truth, still, 0.001, 15)};
  SubjectCalibrationOptions options;
  options.bundle.threads = 2;
  const SubjectCalibrationResult result = CalibrateSubject(subject_template, trials, options);
  int undetermined = 0;
  for (const SegmentResult& s : result.summary.segments) undetermined += !s.determined;
  EXPECT_GT(undetermined, static_cast<int>(result.summary.segments.size()) / 2);
  EXPECT_FALSE(result.summary.undetermined.empty());
}

TEST(SubjectCalibration, RefusesTrialsWithoutEnoughMarkers) {
  const Model truth = Human41();
  const SubjectTemplate subject_template = Perturb(truth, 41);
  TrialMarkers trial = Observe(truth, RangeOfMotion(truth, 1.0, 10), 0.001, 16);
  // Every frame loses 40 % of its markers.
  for (int t = 0; t < trial.num_frames; ++t) {
    for (int m = 0; m < truth.num_markers(); ++m) {
      if ((m + t) % 5 < 2)
        trial.positions.row(static_cast<int64_t>(t) * truth.num_markers() + m).setConstant(NAN);
    }
  }
  const InputError error = test::ExpectInputError(
      [&] { CalibrateSubject(subject_template, {trial}, SubjectCalibrationOptions()); });
  EXPECT_EQ(error.file(), "synthetic.labels.h5");
  EXPECT_CONTAINS(error.problem(), "no frame");
  EXPECT_CONTAINS(error.remedy(), "--min-marker-fraction");
}

TEST(SubjectFrames, ATrialMissingMostMarkersIsNamed) {
  const Model model = Human41();
  std::vector<std::string> names = {"LFHD", "RFHD", "C7", "ZZZ"};
  std::vector<double> positions(2 * names.size() * 3, 0.5);
  const InputError error = test::ExpectInputError(
      [&] { MatchTrialMarkers(model, names, positions, 2, "few.labels.h5"); });
  EXPECT_EQ(error.file(), "few.labels.h5");
  EXPECT_CONTAINS(error.problem(), "only 3 of the marker set's 40 markers");
  EXPECT_CONTAINS(error.problem(), "LBHD");
}

// The all-frames pass from the joint fit's poses: a clip whose first frame
// the default pose's start fits in a wrong minimum that the warm start
// carries forward;
// with the true pose of one frame in the middle as a seed, the backward sweep
// from it and the forward one after it fit every frame (the opencap_sts1
// failure: the right arm 13-20 cm off through most of the trial).
TEST(SubjectFrames, ASeededFrameLeadsItsNeighboursOutOfAWrongMinimum) {
  const Model model = Human41();
  const int shoulder = model.link(model.FindLink("shoulder_r")).first_dof;
  // Every joint at a seeded point of its range (seed 13: the default
  // pose's start misses it by half a metre), the right shoulder moving.
  std::mt19937_64 rng(13);
  Eigen::VectorXd base = model.DefaultPose();
  for (int k = model.link(0).num_dof; k < model.num_dof(); ++k) {
    const Dof& dof = model.dof(k);
    if (std::isfinite(dof.lower) && std::isfinite(dof.upper))
      base[k] = std::uniform_real_distribution<double>(dof.lower, dof.upper)(rng);
  }
  Eigen::MatrixXd motion(20, model.num_dof());
  for (int t = 0; t < 20; ++t) {
    Eigen::VectorXd q = base;
    q[shoulder] += 0.01 * t;
    ClampToLimits(model, &q);
    motion.row(t) = q.transpose();
  }
  const std::vector<TrialMarkers> trials = {Observe(model, motion, 0.0, 1)};
  const std::vector<FrameCandidate> plain = SolveFramePoses(model, trials, {}, 1);
  std::vector<FrameCandidate> seeds(1);
  seeds[0].frame = 10;
  seeds[0].q = motion.row(10).transpose();
  const std::vector<FrameCandidate> seeded = SolveFramePoses(model, trials, {}, 1, &seeds);
  ASSERT_EQ(plain.size(), 20u);
  ASSERT_EQ(seeded.size(), 20u);
  double plain_worst = 0, seeded_worst = 0;
  for (int t = 0; t < 20; ++t) {
    plain_worst = std::max(plain_worst, plain[t].rms_residual_m);
    seeded_worst = std::max(seeded_worst, seeded[t].rms_residual_m);
    EXPECT_LE(seeded[t].rms_residual_m, plain[t].rms_residual_m + 1e-9) << "frame " << t;
  }
  std::fprintf(stderr, "worst frame RMS: %.1f mm from the default pose, %.3f mm seeded\n",
               1e3 * plain_worst, 1e3 * seeded_worst);
  EXPECT_GT(plain_worst, 0.01);  // the wrong minimum this test is about
  EXPECT_LT(seeded_worst, 0.001);
}

// A point labeled wrong in the file (nick_freeform: RTOE on a point 0.7-1.4 m
// from RANK while the other foot markers are unseen) is left out; the range
// of motion (knee and hip flexion change thigh-to-ankle distances by tens of
// centimetres), skin motion, and the markers around the stray one are kept.
TEST(SubjectFrames, AStrayPositionFarFromItsNeighboursIsLeftOut) {
  const Model model = Human41();
  TrialMarkers trial = Observe(model, RangeOfMotion(model, 3, 3), 0.001, 4);
  const int toe = model.FindMarker("RTOE"), thigh = model.FindMarker("RTHI");
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> skin(-0.02, 0.02);
  std::vector<char> stray(trial.num_frames, 0);
  for (int t = 0; t < trial.num_frames; ++t) {
    trial.positions.row(static_cast<int64_t>(t) * trial.num_markers + thigh) +=
        Eigen::RowVector3d(skin(rng), skin(rng), skin(rng));
    if (t % 5 != 0) continue;
    // 20 % of the frames: the toe's label on a point 0.8 m off, its link's
    // other markers unseen.
    stray[t] = 1;
    trial.positions.row(static_cast<int64_t>(t) * trial.num_markers + toe) +=
        Eigen::RowVector3d(0.5, -0.6, 0.1);
    for (const char* name : {"RHEE", "RMT5"})
      trial.positions.row(static_cast<int64_t>(t) * trial.num_markers + model.FindMarker(name))
          .setConstant(std::nan(""));
  }
  const std::vector<int64_t> dropped = DropStrayPositions(model, 0.1, &trial);
  int64_t total = 0;
  for (int64_t d : dropped) total += d;
  EXPECT_EQ(dropped[toe], std::count(stray.begin(), stray.end(), 1));
  EXPECT_EQ(total, dropped[toe]);
  for (int t = 0; t < trial.num_frames; ++t) {
    EXPECT_EQ(trial.Frame(t).row(toe).allFinite(), !stray[t]) << "frame " << t;
  }
}

TEST(SubjectFrames, FrameRangesParse) {
  EXPECT_EQ(ParseFrameRanges("2:5,8", 10), (std::vector<int>{2, 3, 4, 8}));
  EXPECT_EQ(ParseFrameRanges("7:", 10), (std::vector<int>{7, 8, 9}));
  EXPECT_EQ(ParseFrameRanges("8:20", 10), (std::vector<int>{8, 9}));
  EXPECT_THROW(ParseFrameRanges("5:2", 10), UsageError);
  EXPECT_THROW(ParseFrameRanges("a:b", 10), UsageError);
  EXPECT_THROW(ParseFrameRanges("", 10), UsageError);
}

TEST(SubjectTemplate, AMarkerOnALinkTheTemplateLacksIsNamedWithItsLine) {
  SubjectTemplate subject_template;
  subject_template.model = Human41();
  const std::string text =
      "format: mc.markerset\nformat_version: 1\nmarkers:\n"
      "  - {name: LFHD, link: head, offset: [0.08, 0.05, 0.1]}\n"
      "  - {name: LKNE, link: kne_l}\n";
  const InputError error =
      test::ExpectInputError([&] { ParseSubjectMarkerSet(text, "set.yaml", &subject_template); });
  EXPECT_EQ(error.file(), "set.yaml");
  EXPECT_CONTAINS(error.place(), "line 5");
  EXPECT_CONTAINS(error.problem(), "kne_l");
  EXPECT_CONTAINS(error.remedy(), "knee_l");
  // The template keeps its markers.
  EXPECT_EQ(subject_template.model.num_markers(), 40);

  const std::string lenient =
      "format: mc.markerset\nformat_version: 1\nmarkers:\n"
      "  - {name: LFHD, link: head, offset: [0.08, 0.05, 0.1]}\n"
      "  - {name: LKNE, link: knee_l}\n";
  ParseSubjectMarkerSet(lenient, "set.yaml", &subject_template);
  ASSERT_EQ(subject_template.model.num_markers(), 2);
  EXPECT_EQ(subject_template.offset_known, (std::vector<char>{1, 0}));
}

}  // namespace
}  // namespace mc
