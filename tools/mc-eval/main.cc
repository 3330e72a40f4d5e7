// mc-eval: scores a stage file (centroids, points, labels, pose) against its
// ground truth, or one labels file against another (--against).

#include <cstdio>

#include "core/util/tool_main.h"
#include "tools/mc-eval/eval.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Scores a stage file against the ground truth it came from: its own /truth (files of the "
      "virtual studio mc-synth), else the first file with /truth along the provenance (root "
      "attribute 'inputs'), or the file given with --truth. Prints a short table, or one JSON "
      "object with --json.",
      "mc-eval"};
  mc::CommonOptions common;
  mc::AddCommonOptions(app, &common);
  mc::EvalOptions options;
  bool json = false;
  app.add_option("output", options.output_path,
                 "The stage file to score (*.c2d.h5, *.m3d.h5, *.labels.h5, *.pose.h5)")
      ->required();
  app.add_option("--truth", options.truth_path,
                 "A file holding /truth (written by mc-synth); wins over the file's own truth");
  app.add_option("--against", options.against_path,
                 "Compare with this labels file instead of a truth (same markers and frames)");
  app.add_flag("--json", json, "Print one JSON object instead of the table");
  app.add_option("--gate-px", options.gate_px,
                 "Centroids: farthest a centroid may be from a true projection (px)")
      ->capture_default_str();
  app.add_option("--gate-mm", options.gate_mm,
                 "Points, labels, --against: farthest a position may be from its match (mm)")
      ->capture_default_str();
  return mc::RunTool(app, argc, argv, &common, [&] {
    const mc::EvalSummary summary = mc::RunEval(options);
    const std::string text = json ? summary.Json() + "\n" : summary.Report();
    std::fwrite(text.data(), 1, text.size(), stdout);
    std::fflush(stdout);
  });
}
