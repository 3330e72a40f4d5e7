// mc-export: a stage file as BVH (pose), TRC or C3D (labels) or CSV (any stage file).

#include "core/util/allocator.h"
#include "core/util/log.h"
#include "core/util/tool_main.h"
#include "tools/mc-export/export.h"

// Old spellings (README "Flags"): still accepted, with a warning.
constexpr mc::FlagAlias kOldSpellings[] = {
    {"--units", "--length-unit"},
};

int main(int argc, char** argv) {
  mc::KeepFreedMemoryForReuse();  // a short run over one file (allocator.h)
  CLI::App app{
      "Writes a stage file for other programs: a pose file (*.pose.h5) as BVH (the model's "
      "tree as the hierarchy, Y-up), a labels file (*.labels.h5) as TRC (OpenSim, Y-up) or C3D "
      "(mm, the "
      "file's Z-up world), or "
      "any stage file as CSV (one row per frame, named columns, SI units, the file's world "
      "frame); for OpenSim a pose file as a motion (*.mot, degrees) and a model's markers as a "
      "MarkerSet (*.xml). The format follows the output's extension unless --format names it.",
      "mc-export"};
  mc::CommonOptions common;
  mc::AddCommonOptions(app, &common);
  mc::ExportOptions options;
  app.add_option("input", options.input_path, "The stage file to export (*.pose.h5, ...)")
      ->required();
  app.add_option("-o,--output", options.output_path,
                 "The output: *.bvh, *.trc, *.c3d, *.csv, *.mot (OpenSim motion) or *.xml (OpenSim "
                 "MarkerSet)")
      ->required();
  app.add_option(
      "--format,--to", options.format,
      "bvh, trc, c3d, csv, mot or osim-markers (default: from the extension; needed with -o -)");
  app.add_option("--frames", options.frames,
                 "A:B exports the file's rows A to B-1 (0-based; '10:' and ':100' work too); "
                 "default all");
  app.add_option("--rotation-order", options.rotation_order,
                 "BVH: the Euler order of every joint's rotation channels (XYZ, XZY, YXZ, YZX, "
                 "ZXY, ZYX); ZXY writes 'Zrotation Xrotation Yrotation', R = Rz*Rx*Ry")
      ->capture_default_str();
  app.add_option("--length-unit", options.units,
                 "BVH and TRC length unit: m, cm or mm (default: cm for BVH, mm for TRC); CSV "
                 "is always m, C3D mm");
  app.add_option("--up", options.up,
                 "The up axis of the input's world: z (the toolchain's convention) or y. BVH "
                 "and TRC are Y-up: with z, world (x, y, z) is written as (x, z, -y); CSV and C3D "
                 "keep the world frame")
      ->capture_default_str();
  app.add_flag("--rotation-only", options.rotation_only,
               "BVH: only rotation channels below the root (joints that translate, e.g. BVH "
               "joints with animated position channels, lose their translation, with a warning)");
  return mc::RunTool(app, argc, argv, &common, kOldSpellings, [&] {
    const mc::ExportSummary summary = mc::RunExport(options);
    MC_LOG(kInfo) << summary.Report();
  });
}
