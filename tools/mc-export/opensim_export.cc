#include "tools/mc-export/opensim_export.h"

#include <cmath>
#include <filesystem>

#include "core/util/error.h"
#include "core/util/log.h"
#include "formats/opensim/any_model.h"
#include "formats/opensim/marker_set_xml.h"
#include "formats/opensim/mot_file.h"
#include "formats/opensim/osim_model.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/pose_file.h"
#include "formats/subject/model_file.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

bool IsModelPath(const std::string& path) {
  const std::string extension = std::filesystem::path(path).extension().string();
  return extension == ".yaml" || extension == ".yml" || IsOsimPath(path);
}

void WriteMot(const ExportOptions& options, ExportSummary* summary) {
  const PoseData pose = ReadPoseFile(options.input_path);
  summary->input_kind = "mc.pose";
  if (pose.trial.model_yaml.empty()) {
    throw InputError(options.input_path, "/model",
                     "the file carries no subject model, and .mot needs to know which "
                     "coordinates are rotations",
                     "export a pose file written by mc-solve");
  }
  if (!(pose.trial.frame_rate_hz > 0)) {
    throw InputError(options.input_path, "frame_rate_hz", "the frame rate is missing",
                     "solve a trial that has its frame rate");
  }
  const Model model = ParseModelYaml(pose.trial.model_yaml, options.input_path + ":/model");
  const int dof = pose.num_coordinates();
  if (model.num_dof() != dof) {
    throw InputError(
        options.input_path, "/pose/q",
        "has " + std::to_string(dof) + " coordinates, its model " + std::to_string(model.num_dof()),
        "the file is inconsistent: solve the trial again");
  }
  for (const Link& link : model.links()) {
    if (link.joint.type == JointType::kBall || link.joint.type == JointType::kFree) {
      MC_LOG(kWarning) << options.input_path << ": link '" << link.name << "' has a "
                       << ToString(link.joint.type)
                       << " joint: its .mot columns are rotation-vector components (in degrees), "
                          "which no OpenSim coordinate matches; .mot suits models read from .osim";
      break;
    }
  }
  Motion motion;
  motion.in_degrees = true;
  motion.columns = pose.coordinate_names;
  std::vector<int64_t> rows;
  for (int64_t t = 0; t < pose.num_frames; ++t) {
    bool usable = true;
    for (double v : pose.Q(t)) usable &= std::isfinite(v);
    if (usable) {
      rows.push_back(t);
    } else {
      ++summary->frames_held;
    }
  }
  motion.values.resize(static_cast<int>(rows.size()), dof);
  for (size_t r = 0; r < rows.size(); ++r) {
    const int64_t t = rows[r];
    motion.time_s.push_back(OpenSimFrameTime(pose.trial.frame_index[t], pose.trial.frame_rate_hz));
    for (int d = 0; d < dof; ++d) {
      motion.values(static_cast<int>(r), d) =
          pose.Q(t)[d] * (model.dof(d).rotational ? kDegPerRad : 1.0);
    }
  }
  WriteMotFile(options.output_path, motion);
  summary->frames_in_file = pose.num_frames;
  summary->frames_written = static_cast<int64_t>(rows.size());
  summary->columns = dof;
}

void WriteMarkerSet(const ExportOptions& options, ExportSummary* summary) {
  Model model;
  if (IsModelPath(options.input_path)) {
    model = ReadAnyModelFile(options.input_path);
    summary->input_kind = "model";
  } else {
    const TrialInfo trial = ReadTrialInfo(options.input_path);
    if (trial.model_yaml.empty()) {
      throw InputError(options.input_path, "/model", "the file carries no subject model",
                       "export the model file (*.yaml) itself");
    }
    model = ParseModelYaml(trial.model_yaml, options.input_path + ":/model");
    summary->input_kind = "stage file";
  }
  yaml::WriteTextFileAtomically(options.output_path, MarkerSetToOsimXml(model));
  summary->columns = model.num_markers();
}

}  // namespace

void RunOpenSimExport(const ExportOptions& options, ExportSummary* summary) {
  if (!options.frames.empty()) {
    throw UsageError("--frames does not apply to OpenSim outputs (.mot, MarkerSet .xml)");
  }
  if (summary->format == ExportFormat::kMot) {
    WriteMot(options, summary);
  } else {
    WriteMarkerSet(options, summary);
  }
}

}  // namespace mc
