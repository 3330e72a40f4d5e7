#include "formats/stage/stage_internal.h"

#include <cmath>
#include <set>

#include "core/util/atomic_file.h"
#include "core/util/error.h"
#include "core/util/std_streams.h"
#include "formats/hdf5/bulk_chunks.h"

namespace mc::stage_internal {
namespace {

constexpr const char* kDamagedRemedy =
    "the file is damaged or was not written by this toolchain; rebuild it with the stage that "
    "wrote it (formats/SPEC.md describes the layout)";

struct KindInfo {
  FileKind kind;
  const char* format;
  const char* what;
};
constexpr KindInfo kKinds[] = {
    {FileKind::kFrames, "mc.frames", "camera images, from mc-record or mc-synth, *.frames.h5"},
    {FileKind::kCentroids, "mc.centroids", "2D centroids, from mc-centroid, *.c2d.h5"},
    {FileKind::kPoints, "mc.points", "3D points, from mc-triangulate, *.m3d.h5"},
    {FileKind::kLabels, "mc.labels", "labeled markers, from mc-label, *.labels.h5"},
    {FileKind::kPose, "mc.pose", "joint angles, from mc-solve, *.pose.h5"},
};

const KindInfo& Info(FileKind kind) {
  for (const KindInfo& info : kKinds) {
    if (info.kind == kind) return info;
  }
  MC_CHECK(false) << "unknown file kind " << static_cast<int>(kind);
  return kKinds[0];
}

}  // namespace

MaybeProblem CheckCount(const std::string& place, size_t actual, size_t expected,
                        const std::string& why) {
  if (actual == expected) return std::nullopt;
  return Problem{place, "has " + std::to_string(actual) + " values, but " + why + " needs " +
                            std::to_string(expected)};
}

MaybeProblem CheckOffsets(const std::string& place, const std::vector<int64_t>& offsets,
                          size_t rows, size_t total, const std::string& total_place) {
  if (offsets.size() != rows + 1) {
    return Problem{place, "has " + std::to_string(offsets.size()) + " offsets, but " +
                              std::to_string(rows) + " rows need " + std::to_string(rows + 1)};
  }
  if (offsets[0] != 0) {
    return Problem{place, "starts at " + std::to_string(offsets[0]) + " instead of 0"};
  }
  for (size_t i = 1; i < offsets.size(); ++i) {
    if (offsets[i] < offsets[i - 1]) {
      return Problem{place, "decreases at index " + std::to_string(i) + " (" +
                                std::to_string(offsets[i - 1]) + " then " +
                                std::to_string(offsets[i]) + ")"};
    }
  }
  if (static_cast<size_t>(offsets.back()) != total) {
    return Problem{place, "ends at " + std::to_string(offsets.back()) + ", but " + total_place +
                              " has " + std::to_string(total) + " entries"};
  }
  return std::nullopt;
}

MaybeProblem CheckNames(const std::string& place, const std::vector<std::string>& names,
                        bool as_group_names) {
  std::set<std::string> seen;
  for (const std::string& name : names) {
    if (name.empty()) return Problem{place, "holds an empty name"};
    if (as_group_names && (name.find('/') != std::string::npos || name == "." || name == "..")) {
      return Problem{place, "name '" + name + "' cannot be an HDF5 group name"};
    }
    if (!seen.insert(name).second) return Problem{place, "holds '" + name + "' twice"};
  }
  return std::nullopt;
}

MaybeProblem CheckTrial(const TrialInfo& trial) {
  if (!(std::isfinite(trial.frame_rate_hz) && trial.frame_rate_hz > 0)) {
    return Problem{"root attribute 'frame_rate_hz'",
                   "is " + std::to_string(trial.frame_rate_hz) + ", not a positive rate"};
  }
  for (size_t i = 1; i < trial.frame_index.size(); ++i) {
    if (trial.frame_index[i] <= trial.frame_index[i - 1]) {
      return Problem{"/frame_index", "is not strictly increasing at frame " + std::to_string(i) +
                                         " (" + std::to_string(trial.frame_index[i - 1]) +
                                         " then " + std::to_string(trial.frame_index[i]) + ")"};
    }
  }
  return std::nullopt;
}

void CheckForWrite(const MaybeProblem& problem, const char* writer) {
  MC_CHECK(!problem.has_value()) << writer << ": " << problem->place << ": " << problem->text;
}

void ThrowIfProblem(const h5::File& file, const MaybeProblem& problem) {
  if (problem) throw InputError(file.name(), problem->place, problem->text, kDamagedRemedy);
}

void WriteHeader(h5::File& file, FileKind kind, const Provenance& provenance,
                 const TrialInfo& trial, bool write_frame_index) {
  file.WriteStringAttribute("/", "format", FileKindFormat(kind));
  file.WriteStringAttribute("/", "format_version", kStageFormatVersion);
  file.WriteStringAttribute("/", "creator", provenance.creator);
  file.WriteStringAttribute("/", "creator_version", provenance.creator_version);
  file.WriteStringAttribute("/", "command_line", provenance.command_line);
  file.WriteStringListAttribute("/", "inputs", provenance.inputs);
  file.WriteStringListAttribute("/", "history", provenance.history);
  if (!provenance.notes.empty()) file.WriteStringListAttribute("/", "notes", provenance.notes);
  file.WriteStringAttribute("/", "created_utc", UtcNowIso8601());
  file.WriteNumberAttribute<double>("/", "frame_rate_hz", trial.frame_rate_hz);
  file.WriteString("/calibration", trial.calibration_yaml);
  file.WriteString("/model", trial.model_yaml);
  if (write_frame_index) {
    WriteArray<int64_t>(file, "/frame_index", trial.frame_index, {trial.frame_index.size()});
  }
}

void RequireKind(const h5::File& file, FileKind kind) {
  FileKind actual = ReadFileKind(file);
  if (actual == kind) return;
  const KindInfo& have = Info(actual);
  const KindInfo& need = Info(kind);
  throw InputError(file.name(), "",
                   std::string("is a ") + have.format + " file (" + have.what + "), but a " +
                       need.format + " file is needed here",
                   std::string("give a ") + need.format + " file (" + need.what + ")");
}

TrialInfo ReadTrial(const h5::File& file, bool read_frame_index) {
  TrialInfo trial;
  trial.frame_rate_hz = file.ReadNumberAttribute<double>("/", "frame_rate_hz");
  trial.calibration_yaml = file.ReadString("/calibration");
  trial.model_yaml = file.ReadString("/model");
  if (read_frame_index)
    trial.frame_index = file.ReadDataset<int64_t>("/frame_index", {h5::kAnyDim});
  ThrowIfProblem(file, CheckTrial(trial));
  return trial;
}

h5::DatasetOptions BulkOptions() {
  h5::DatasetOptions options;
  options.deflate_level = 1;
  options.shuffle = true;
  // Measured values (positions, angles: 1.1-1.2x) are stored shuffled
  // only; indices, flags, constant columns are deflated (formats/SPEC.md,
  // "Bulk arrays").
  options.deflate_below_ratio = kStageDeflateBelowRatio;
  return options;
}

void WriteAtomically(const std::string& path, const std::function<void(h5::File&)>& write,
                     int threads) {
  AtomicStageFile output(path);
  if (threads <= 1) {
    write(output.file());
  } else {
    h5::DeferredBulkWrites deferred(threads);
    write(output.file());
    deferred.Finish(output.file().name());
  }
  output.Commit();
}

AtomicStageFile::AtomicStageFile(const std::string& path) {
  if (IsStdStreamPath(path)) {
    // Built in memory and written out whole when complete: a failure on the
    // way leaves stdout empty, and the next stage says so.
    RequireStdoutIsNotTerminal();
    file_ = std::make_unique<h5::File>(h5::File::CreateInMemory("stdout"));
    return;
  }
  output_ = std::make_unique<AtomicOutputFile>(path);
  file_ = std::make_unique<h5::File>(h5::File::Create(output_->temp_path(), path));
}

AtomicStageFile::~AtomicStageFile() = default;

void AtomicStageFile::Commit() {
  if (output_ == nullptr) {
    std::vector<uint8_t> image = file_->ToBytes();
    file_->Close();
    WriteToStdout(image);
    return;
  }
  file_->Close();
  output_->Commit();
}

h5::File OpenForReading(const std::string& path) { return h5::File::Open(path); }

}  // namespace mc::stage_internal

namespace mc {

const char* FileKindFormat(FileKind kind) { return stage_internal::Info(kind).format; }

}  // namespace mc
