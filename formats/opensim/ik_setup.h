#pragma once

// OpenSim's InverseKinematicsTool setup (Setup_IK.xml): the marker tasks'
// weights, the coordinate tasks, the time range and the files it names.

#include <limits>
#include <string>
#include <vector>

namespace mc {

struct IkMarkerTask {
  std::string name;
  bool apply = true;
  double weight = 1;
};

struct IkCoordinateTask {
  std::string name;
  bool apply = true;
  double weight = 1;
  // default_value: the model's default; manual_value: `value`; from_file is
  // not supported (an InputError).
  bool use_default_value = true;
  double value = 0;  // rad or m (OpenSim's setup files use SI units)
};

struct IkSetup {
  std::string model_file, marker_file, output_motion_file;
  double start_time_s = -std::numeric_limits<double>::infinity();
  double end_time_s = std::numeric_limits<double>::infinity();
  double accuracy = 1e-5;
  std::vector<IkMarkerTask> marker_tasks;
  std::vector<IkCoordinateTask> coordinate_tasks;
};

IkSetup ReadIkSetupFile(const std::string& path);
IkSetup ParseIkSetup(const std::string& text, const std::string& source_name);

}  // namespace mc
