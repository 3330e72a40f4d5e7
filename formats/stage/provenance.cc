#include "formats/stage/provenance.h"

#include <chrono>
#include <ctime>

#include "core/util/error.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/stage_internal.h"
#include "formats/stage/trial_info.h"

namespace mc {
namespace {

constexpr FileKind kAllKinds[] = {FileKind::kFrames, FileKind::kCentroids, FileKind::kPoints,
                                  FileKind::kLabels, FileKind::kPose};

// "1.0" -> 1; false when not MAJOR.MINOR.
bool ParseMajor(const std::string& version, int* major) {
  size_t dot = version.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == version.size()) return false;
  for (size_t i = 0; i < version.size(); ++i) {
    if (i != dot && (version[i] < '0' || version[i] > '9')) return false;
  }
  if (dot > 6) return false;
  *major = std::stoi(version.substr(0, dot));
  return true;
}

}  // namespace

FileKind ReadFileKind(const h5::File& file) {
  if (!file.HasAttribute("/", "format")) {
    throw InputError(file.name(), "",
                     "is an HDF5 file but not a stage file (no 'format' attribute)",
                     "give a file written by this toolchain (formats/SPEC.md)");
  }
  std::string format = file.ReadStringAttribute("/", "format");
  FileKind kind = FileKind::kFrames;
  bool known = false;
  for (FileKind candidate : kAllKinds) {
    if (format == FileKindFormat(candidate)) {
      kind = candidate;
      known = true;
    }
  }
  if (!known) {
    throw InputError(file.name(), "root attribute 'format'",
                     "'" + format + "' is not a stage file format this build reads",
                     "give a mc.frames, mc.centroids, mc.points, mc.labels or mc.pose file");
  }
  std::string version = file.ReadStringAttribute("/", "format_version");
  int major = 0;
  if (!ParseMajor(version, &major)) {
    throw InputError(file.name(), "root attribute 'format_version'",
                     "'" + version + "' is not a MAJOR.MINOR version",
                     "the file is damaged; rebuild it with the stage that wrote it");
  }
  if (major != kStageFormatMajor) {
    bool newer = major > kStageFormatMajor;
    throw InputError(file.name(), "root attribute 'format_version'",
                     "this " + format + " file has format_version " + version + ", " +
                         (newer ? "newer than" : "older than") + " the version this build reads (" +
                         std::to_string(kStageFormatMajor) + ".x)",
                     newer ? "update the toolchain, or rebuild the file with this version"
                           : "rebuild the file with this version of the toolchain");
  }
  return kind;
}

FileKind ReadFileKind(const std::string& path) { return ReadFileKind(h5::File::Open(path)); }

Provenance ReadProvenance(const h5::File& file) {
  ReadFileKind(file);
  Provenance provenance;
  provenance.creator = file.ReadStringAttribute("/", "creator");
  provenance.creator_version = file.ReadStringAttribute("/", "creator_version");
  provenance.command_line = file.ReadStringAttribute("/", "command_line");
  provenance.inputs = file.ReadStringListAttribute("/", "inputs");
  if (file.HasAttribute("/", "history")) {
    provenance.history = file.ReadStringListAttribute("/", "history");
  }
  if (file.HasAttribute("/", "notes")) {
    provenance.notes = file.ReadStringListAttribute("/", "notes");
  }
  provenance.created_utc = file.ReadStringAttribute("/", "created_utc");
  return provenance;
}

Provenance ReadProvenance(const std::string& path) { return ReadProvenance(h5::File::Open(path)); }

void CarryHistory(const Provenance& input, Provenance* output) {
  output->history.insert(output->history.end(), input.history.begin(), input.history.end());
  output->history.push_back(input.creator + " " + input.creator_version + " at " +
                            input.created_utc + ": " + input.command_line);
}

std::string UtcNowIso8601() {
  std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buffer;
}

TrialInfo ReadTrialInfo(const h5::File& file) {
  FileKind kind = ReadFileKind(file);
  TrialInfo trial = stage_internal::ReadTrial(file, true);
  // An unfinished frames file may hold frames after its last flush.
  if (kind == FileKind::kFrames) {
    int64_t written = file.ReadNumberAttribute<int64_t>("/", "frames_written");
    if (written >= 0 && static_cast<size_t>(written) < trial.frame_index.size()) {
      trial.frame_index.resize(static_cast<size_t>(written));
    }
  }
  return trial;
}

TrialInfo ReadTrialInfo(const std::string& path) { return ReadTrialInfo(h5::File::Open(path)); }

}  // namespace mc
