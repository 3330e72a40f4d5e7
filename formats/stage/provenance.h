#pragma once

#include <string>
#include <vector>

namespace mc {

namespace h5 {
class File;
}  // namespace h5

// The major.minor version of the stage file formats this build writes. A
// reader accepts any minor version of its major and refuses a newer major.
inline constexpr const char* kStageFormatVersion = "1.0";
inline constexpr int kStageFormatMajor = 1;

// Who wrote a stage file, and from what: root attributes creator,
// creator_version, command_line, inputs, history, created_utc.
struct Provenance {
  std::string creator;              // "mc-centroid"
  std::string creator_version;      // mc::kVersion of the writing build
  std::string command_line;         // as typed (mc::CommandLineString, core/util/tool_main.h)
  std::vector<std::string> inputs;  // the paths the stage read
  // The steps before this one, oldest first, one line each
  // ("mc-centroid 0.1.0 at 2024-05-01T12:00:00Z: mc-centroid in.h5 -o out.h5");
  // a stage fills it from its inputs with CarryHistory.
  std::vector<std::string> history;
  // What this stage did or found that a reader of the file should know, one
  // line each ("placement: ...", "warning: ..."); stored only when not empty.
  std::vector<std::string> notes;
  // When the file was written (UTC, ISO 8601 "2024-05-01T12:00:00Z"). Writers
  // set it themselves, ignoring this field; ReadProvenance fills it.
  std::string created_utc;
};

enum class FileKind { kFrames, kCentroids, kPoints, kLabels, kPose };

// The `format` attribute of a kind: "mc.frames", "mc.centroids", "mc.points",
// "mc.labels", "mc.pose".
const char* FileKindFormat(FileKind kind);

// The kind of a stage file. Throws InputError naming the file when it is not
// an HDF5 file, has no or an unknown `format`, or a newer major version.
FileKind ReadFileKind(const std::string& path);
FileKind ReadFileKind(const h5::File& file);

// The provenance of a stage file of any kind (created_utc filled).
Provenance ReadProvenance(const std::string& path);
Provenance ReadProvenance(const h5::File& file);

// Appends the steps that made `input` (its history, then `input` itself) to
// output->history; a stage calls it once per stage file it read.
void CarryHistory(const Provenance& input, Provenance* output);

// Now, as UTC ISO 8601 ("2024-05-01T12:00:00Z").
std::string UtcNowIso8601();

}  // namespace mc
