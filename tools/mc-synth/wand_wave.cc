#include "tools/mc-synth/wand_wave.h"

#include <cmath>
#include <random>

#include "core/geometry/rotation.h"
#include "tools/mc-synth/rigid_body_model.h"

namespace mc {

Model WandModel(const Wand& wand) {
  std::vector<Eigen::Vector3d> positions;
  for (int i = 0; i < wand.marker_count; ++i)
    positions.emplace_back(wand.marker_position_m[i], 0, 0);
  return RigidBodyModel("wand",
                        {wand.marker_names.begin(), wand.marker_names.begin() + wand.marker_count},
                        positions);
}

Eigen::MatrixXd WandWaveMotion(const WandWaveOptions& options) {
  const int frames =
      std::max(1, static_cast<int>(std::lround(options.duration_s * options.frame_rate_hz)));
  std::mt19937_64 rng(options.seed ^ 0x3a4d3a7eULL);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  const Eigen::Vector3d phases(phase(rng), phase(rng), phase(rng));
  const double azimuth_phase = phase(rng), elevation_phase = phase(rng);
  // Incommensurate frequencies (Hz): the path does not repeat within a trial.
  const Eigen::Vector3d frequency(0.071, 0.113, 0.167);
  Eigen::Vector3d centre = 0.5 * (options.volume_min + options.volume_max);
  // The wand's centre reaches to 5 cm from every face (its ends may poke out):
  // samples near the image borders pin down the distortion and principal point.
  Eigen::Vector3d reach =
      (0.5 * (options.volume_max - options.volume_min).array() - 0.05).max(0.0).matrix();
  // ... but no marker goes below the floor.
  const double lowest = options.volume_min.z() + 0.5 * options.wand_length_m;
  const double highest = options.volume_max.z() - 0.05;
  if (highest > lowest) {
    centre.z() = 0.5 * (lowest + highest);
    reach.z() = 0.5 * (highest - lowest);
  }
  Eigen::MatrixXd motion(frames, 6);
  for (int f = 0; f < frames; ++f) {
    const double t = f / options.frame_rate_hz;
    Eigen::Vector3d wand_centre;
    for (int k = 0; k < 3; ++k) {
      wand_centre[k] = centre[k] + reach[k] * std::sin(2 * M_PI * frequency[k] * t + phases[k]);
    }
    const double azimuth = 2 * M_PI * 0.23 * t + azimuth_phase;
    const double elevation = 1.2 * std::sin(2 * M_PI * 0.31 * t + elevation_phase);
    const Eigen::Matrix3d rotation =
        (Eigen::AngleAxisd(azimuth, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(-elevation, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(2 * M_PI * 0.4 * t, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    const Eigen::Vector3d axis = rotation.col(0);
    const Eigen::Vector3d first_marker = wand_centre - 0.5 * options.wand_length_m * axis;
    motion.block<1, 3>(f, 0) = first_marker.transpose();
    motion.block<1, 3>(f, 3) = LogSO3(rotation).transpose();
  }
  return motion;
}

}  // namespace mc
