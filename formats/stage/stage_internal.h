#pragma once

// Shared by the stage file readers and writers (not for tools): the common
// header of every stage file, validation and atomic whole-file writes.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/trial_info.h"

namespace mc {
class AtomicOutputFile;
}  // namespace mc

namespace mc::stage_internal {

// A broken rule of a file's content: the dataset (or attribute) and what is
// wrong. Writers treat one as a bug of the caller (MC_CHECK), readers as a
// damaged file (InputError naming the dataset).
struct Problem {
  std::string place;
  std::string text;
};
using MaybeProblem = std::optional<Problem>;

#define MC_RETURN_IF_PROBLEM(expression)                                                 \
  do {                                                                                   \
    if (::mc::stage_internal::MaybeProblem mc_problem = (expression)) return mc_problem; \
  } while (0)

// `actual` must equal `expected` ("has 5 values, but <why> needs 12").
MaybeProblem CheckCount(const std::string& place, size_t actual, size_t expected,
                        const std::string& why);
// CSR offsets: `rows` + 1 values, starting at 0, never decreasing, ending at
// `total` (the length of `total_place`).
MaybeProblem CheckOffsets(const std::string& place, const std::vector<int64_t>& offsets,
                          size_t rows, size_t total, const std::string& total_place);
// Every value in [low, high).
template <typename T>
MaybeProblem CheckRange(const std::string& place, const std::vector<T>& values, int64_t low,
                        int64_t high, const std::string& meaning) {
  for (size_t i = 0; i < values.size(); ++i) {
    int64_t value = static_cast<int64_t>(values[i]);
    if (value < low || value >= high) {
      return Problem{place, "value " + std::to_string(value) + " at index " + std::to_string(i) +
                                " is outside [" + std::to_string(low) + ", " +
                                std::to_string(high) + ") (" + meaning + ")"};
    }
  }
  return std::nullopt;
}
// Names non-empty and unique (and, for HDF5 group names, without '/').
MaybeProblem CheckNames(const std::string& place, const std::vector<std::string>& names,
                        bool as_group_names = false);
// frame_rate_hz positive and finite, frame_index strictly increasing.
MaybeProblem CheckTrial(const TrialInfo& trial);

// Writers: a problem is a bug of the caller.
void CheckForWrite(const MaybeProblem& problem, const char* writer);
// Readers: throws InputError(file, place, text, remedy).
void ThrowIfProblem(const h5::File& file, const MaybeProblem& problem);

// The root attributes (format, format_version, creator, ..., frame_rate_hz)
// and the trial datasets (/calibration, /model, and /frame_index when
// `write_frame_index`).
void WriteHeader(h5::File& file, FileKind kind, const Provenance& provenance,
                 const TrialInfo& trial, bool write_frame_index = true);
// Throws InputError unless the file is a stage file of `kind` with a major
// version this build reads.
void RequireKind(const h5::File& file, FileKind kind);
// frame_rate_hz, calibration and model, and /frame_index when `read_frame_index`
// (validated).
TrialInfo ReadTrial(const h5::File& file, bool read_frame_index = true);

// A chunk is deflated only where that saves at least a fifth of it.
inline constexpr double kStageDeflateBelowRatio = 0.8;
// Chunked, shuffled, deflate level 1 where it pays (kStageDeflateBelowRatio):
// the layout of the stage files' arrays.
h5::DatasetOptions BulkOptions();

// A dataset of `count` values (shape [count]) or of `count` rows (the shape
// given), type checked.
template <typename T>
std::vector<T> ReadArray(const h5::File& file, const std::string& path,
                         std::vector<int64_t> shape) {
  return file.ReadDataset<T>(path, shape);
}
template <typename T>
void WriteArray(h5::File& file, const std::string& path, const std::vector<T>& values,
                const h5::Dims& dims) {
  file.WriteDataset<T>(path, values, dims, BulkOptions());
}

// Writes a new file at `path` through an AtomicOutputFile: `write` fills it,
// then it is closed and renamed into place; nothing is left under `path` when
// anything fails. With `threads` > 1 the bulk arrays' chunks are encoded on
// that many threads once `write` returns (h5::DeferredBulkWrites): `write`
// must then not read back what it wrote.
void WriteAtomically(const std::string& path, const std::function<void(h5::File&)>& write,
                     int threads = 1);

// WriteAtomically's steps: the constructor creates the file (the temporary of an AtomicOutputFile,
// or in memory for stdout), file() is filled, Commit() closes it and renames it into place (or
// writes stdout). Destroyed without Commit() (an error on the way): nothing is left under `path`.
class AtomicStageFile {
 public:
  explicit AtomicStageFile(const std::string& path);
  ~AtomicStageFile();
  AtomicStageFile(const AtomicStageFile&) = delete;
  AtomicStageFile& operator=(const AtomicStageFile&) = delete;
  h5::File& file() { return *file_; }
  void Commit();

 private:
  std::unique_ptr<AtomicOutputFile> output_;  // null for stdout
  std::unique_ptr<h5::File> file_;
};

// Opens a stage file for reading.
h5::File OpenForReading(const std::string& path);

}  // namespace mc::stage_internal
