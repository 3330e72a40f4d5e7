#include "tools/mc-eval/eval.h"

#include <cmath>

#include "core/util/error.h"
#include "core/util/json_object.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/provenance.h"
#include "formats/subject/model_file.h"
#include "tools/mc-eval/report.h"
#include "tools/mc-eval/truth_source.h"

namespace mc {
namespace {

// Runs `score`; an InputError without a file name (the metrics do not know
// file names) gets `file` as its file.
template <typename Fn>
auto NamingFile(const std::string& file, Fn&& score) {
  try {
    return score();
  } catch (const InputError& e) {
    if (!e.file().empty()) throw;
    throw InputError(file, e.place(), e.problem(), e.remedy());
  }
}

}  // namespace

void EvalOptions::Validate() const {
  if (output_path.empty()) throw OptionsError("give the stage file to score (OUTPUT.h5)");
  if (!(gate_px > 0) || !std::isfinite(gate_px)) {
    throw OptionsError("--gate-px must be a finite number > 0 (pixels)");
  }
  if (!(gate_mm > 0) || !std::isfinite(gate_mm)) {
    throw OptionsError("--gate-mm must be a finite number > 0 (millimetres)");
  }
  if (!against_path.empty() && !truth_path.empty()) {
    throw OptionsError("--against compares two labels files and takes no --truth");
  }
}

std::string EvalSummary::Report() const {
  std::string out = std::visit([](const auto& s) { return FormatTable(s); }, score);
  out += "  file " + output_path + "  " + (reference_how == "--against" ? "against " : "truth ") +
         reference_path;
  if (reference_how != "--against") out += " (" + reference_how + ")";
  if (!gate_unit.empty()) out += "  gate " + FormatNumber(gate, 3) + " " + gate_unit;
  return out + "\n";
}

std::string EvalSummary::Json() const {
  JsonObject json;
  json.Add("kind", kind).Add("file", output_path);
  if (reference_how == "--against") {
    json.Add("against", reference_path);
  } else {
    json.Add("truth", reference_path).Add("truth_found_by", reference_how);
  }
  if (!gate_unit.empty()) json.Add("gate_" + gate_unit, gate);
  std::visit([&](const auto& s) { AppendJson(s, &json); }, score);
  return json.str();
}

EvalSummary RunEval(const EvalOptions& options) {
  options.Validate();
  const std::string& path = options.output_path;
  const FileKind kind = ReadFileKind(path);
  const double gate_m = options.gate_mm * 1e-3;
  EvalSummary summary;
  summary.output_path = path;

  if (!options.against_path.empty()) {
    for (const std::string& file : {path, options.against_path}) {
      if (ReadFileKind(file) != FileKind::kLabels) {
        throw InputError(file, "root attribute 'format'",
                         std::string("is ") + FileKindFormat(ReadFileKind(file)) +
                             ", but --against compares two labels files (mc.labels)",
                         "give two *.labels.h5 files");
      }
    }
    const LabelsData a = ReadLabelsFile(path);
    const LabelsData b = ReadLabelsFile(options.against_path);
    summary.kind = "labels_agreement";
    summary.reference_path = options.against_path;
    summary.reference_how = "--against";
    summary.gate = options.gate_mm;
    summary.gate_unit = "mm";
    summary.score = CompareLabels(a, b, gate_m, path, options.against_path);
    return summary;
  }

  if (kind == FileKind::kFrames) {
    throw InputError(path, "root attribute 'format'",
                     "is mc.frames (images), which mc-eval does not score",
                     "score the centroids, points, labels or pose file made from it");
  }
  const TruthSource truth = FindTruth(path, options.truth_path);
  summary.reference_path = truth.path;
  summary.reference_how = truth.how;
  switch (kind) {
    case FileKind::kCentroids: {
      const CentroidsData data = ReadCentroidsFile(path);
      summary.kind = "centroids";
      summary.gate = options.gate_px;
      summary.gate_unit = "px";
      summary.score =
          NamingFile(path, [&] { return ScoreCentroids(data, truth.truth, options.gate_px); });
      break;
    }
    case FileKind::kPoints: {
      const PointsData data = ReadPointsFile(path);
      summary.kind = "points";
      summary.gate = options.gate_mm;
      summary.gate_unit = "mm";
      summary.score = NamingFile(path, [&] { return ScorePoints(data, truth.truth, gate_m); });
      break;
    }
    case FileKind::kLabels: {
      const LabelsData data = ReadLabelsFile(path);
      summary.kind = "labels";
      summary.gate = options.gate_mm;
      summary.gate_unit = "mm";
      summary.score = NamingFile(path, [&] { return ScoreLabels(data, truth.truth, gate_m); });
      break;
    }
    case FileKind::kPose: {
      const PoseData data = ReadPoseFile(path);
      if (data.trial.model_yaml.empty()) {
        throw InputError(path, "/model", "the pose file carries no subject model",
                         "write the pose with its model (mc-solve does)");
      }
      const Model model = ParseModelYaml(data.trial.model_yaml, path + ":/model");
      summary.kind = "pose";
      summary.score = NamingFile(path, [&] { return ScorePose(data, model, truth.truth); });
      break;
    }
    case FileKind::kFrames:
      MC_CHECK(false) << "frames files are refused above";
  }
  MC_LOG(kDebug) << "scored " << summary.kind << " file " << path;
  return summary;
}

}  // namespace mc
