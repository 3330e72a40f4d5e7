// mc-import: C3D / TRC / BVH files of other systems -> labels, points or pose files.

#include <cstdio>

#include "core/util/log.h"
#include "core/util/tool_main.h"
#include "tools/mc-import/import.h"

// Old spellings (README "Flags"): still accepted, with a warning.
constexpr mc::FlagAlias kOldSpellings[] = {
    {"--bvh-meters-per-unit", "--bvh-unit-m"},
    {"--ghost-margin", "--ghost-margin-m"},
};

int main(int argc, char** argv) {
  CLI::App app{
      "Imports marker data of other systems. C3D or TRC -> a labels file (markers in metres, "
      "missing samples NaN; C3D angles, forces and virtual points left out unless "
      "--keep-non-markers), or with --as-points a points file (labels dropped, the original "
      "labels kept in /truth for mc-eval). BVH -> a pose file whose model is the BVH skeleton.",
      "mc-import"};
  mc::CommonOptions common;
  mc::AddCommonOptions(app, &common);
  mc::ImportOptions options;
  app.add_option("input", options.input_path,
                 "The file to import (*.c3d, *.trc, *.bvh; *.osim: an OpenSim model -> model YAML)")
      ->required();
  app.add_option("-o,--output", options.output_path,
                 "The stage file to write (*.labels.h5, with --as-points *.m3d.h5, for BVH "
                 "*.pose.h5)")
      ->required();
  app.add_flag("--as-points", options.as_points,
               "C3D/TRC: write a points file (unlabeled 3D points) instead of a labels file");
  app.add_flag("--shuffle", options.shuffle,
               "With --as-points: shuffle the order of the points in every frame");
  app.add_option("--seed", options.seed,
                 "The seed of --shuffle, --drop-fraction and --ghost-fraction")
      ->capture_default_str();
  app.add_option("--drop-fraction", options.drop_fraction,
                 "With --as-points: drop each point with this probability (its /truth position "
                 "becomes NaN: not visible)")
      ->capture_default_str();
  app.add_option("--ghost-fraction", options.ghost_fraction,
                 "With --as-points: add this many ghost points per point of the frame, uniform in "
                 "the bounding box of the frame's points grown by --ghost-margin-m")
      ->capture_default_str();
  app.add_option("--ghost-margin-m", options.ghost_margin_m,
                 "With --ghost-fraction: metres added to the points' bounding box on every side")
      ->capture_default_str();
  app.add_flag("--keep-non-markers", options.keep_non_markers,
               "C3D: keep angles, forces, moments, powers, scalars and virtual points");
  bool keep_zeros = false;
  app.add_flag("--keep-zeros", keep_zeros,
               "Read a point at exactly 0,0,0 as a position (default: missing)");
  app.add_flag("--allow-truncated", options.allow_truncated,
               "C3D: read the complete frames of a file that ends inside its point data (a "
               "damaged recording), with a warning saying how many are missing");
  app.add_option("--file-up", options.file_up,
                 "C3D/TRC: the file's up axis, y or z (default: y for TRC, z for C3D); a Y-up "
                 "file is rotated into the Z-up world");
  app.add_flag("--strip-subject-prefix", options.strip_subject_prefix,
               "Remove a 'Subject:' prefix from marker names (Vicon's 'Male:LFWT' -> 'LFWT')");
  app.add_option("--bvh-unit-m", options.bvh_meters_per_unit,
                 "BVH: metres per file unit (CMU's cgspeed files: 0.056444)")
      ->capture_default_str();
  app.add_option("--bvh-world-up", options.bvh_world_up, "BVH: the model world's up axis, z or y")
      ->capture_default_str();
  return mc::RunTool(app, argc, argv, &common, kOldSpellings, [&] {
    options.zero_is_missing = !keep_zeros;
    options.command_line = mc::CommandLineString(argc, argv);
    const mc::ImportSummary summary = mc::RunImport(options);
    MC_LOG(kInfo) << summary.Report();
  });
}
