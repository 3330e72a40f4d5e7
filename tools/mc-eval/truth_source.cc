#include "tools/mc-eval/truth_source.h"

#include <deque>
#include <filesystem>
#include <set>
#include <unordered_map>

#include "core/util/error.h"
#include "core/util/log.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/trial_info.h"

namespace mc {
namespace {

namespace fs = std::filesystem;

// The file an `inputs` entry of `referrer` means, or "" when none exists.
std::string ResolveInput(const std::string& input, const std::string& referrer) {
  std::error_code ec;
  const fs::path path(input);
  if (path.is_absolute()) return fs::exists(path, ec) ? input : "";
  const fs::path beside = fs::path(referrer).parent_path() / path;
  if (fs::exists(beside, ec)) return beside.lexically_normal().string();
  if (fs::exists(path, ec)) return input;
  return "";
}

std::string Canonical(const std::string& path) {
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(path, ec);
  return ec ? path : canonical.string();
}

std::string JoinVisited(const std::vector<std::string>& notes) {
  std::string text;
  for (size_t i = 0; i < notes.size(); ++i) text += (i > 0 ? ", " : "") + notes[i];
  return text;
}

}  // namespace

TruthData SelectTruthFrames(const TruthData& truth, const std::vector<int64_t>& truth_frame_index,
                            const std::vector<int64_t>& wanted_frame_index,
                            const std::string& truth_name) {
  if (truth_frame_index == wanted_frame_index) return truth;
  std::unordered_map<int64_t, int64_t> row_of;
  for (size_t i = 0; i < truth_frame_index.size(); ++i) row_of[truth_frame_index[i]] = i;
  std::vector<int64_t> rows;
  for (int64_t frame : wanted_frame_index) {
    const auto it = row_of.find(frame);
    if (it == row_of.end()) {
      throw InputError(truth_name, "/frame_index",
                       "has no frame " + std::to_string(frame) + ", which the scored file holds",
                       "give the truth of the same recording (--truth)");
    }
    rows.push_back(it->second);
  }
  TruthData out;
  out.marker_names = truth.marker_names;
  out.coordinate_names = truth.coordinate_names;
  out.camera_ids = truth.camera_ids;
  out.num_frames = static_cast<int>(rows.size());
  const size_t markers = truth.marker_names.size();
  const size_t coordinates = truth.coordinate_names.size();
  const int cameras = truth.num_cameras();
  if (!truth.projection_offsets.empty()) out.projection_offsets.push_back(0);
  for (int64_t row : rows) {
    if (!truth.marker_position.empty()) {
      const auto begin = truth.marker_position.begin() + row * markers * 3;
      out.marker_position.insert(out.marker_position.end(), begin, begin + markers * 3);
    }
    if (!truth.q.empty()) {
      const auto begin = truth.q.begin() + row * coordinates;
      out.q.insert(out.q.end(), begin, begin + coordinates);
    }
    if (truth.projection_offsets.empty()) continue;
    for (int c = 0; c < cameras; ++c) {
      const IndexRange range = truth.Projections(row, c);
      for (int64_t i = range.begin; i < range.end; ++i) {
        out.projection_marker.push_back(truth.projection_marker[i]);
        out.projection_x.push_back(truth.projection_x[i]);
        out.projection_y.push_back(truth.projection_y[i]);
        out.projection_visible.push_back(truth.projection_visible[i]);
      }
      out.projection_offsets.push_back(static_cast<int64_t>(out.projection_marker.size()));
    }
  }
  return out;
}

TruthSource FindTruth(const std::string& output_path, const std::string& truth_path) {
  const std::vector<int64_t> wanted = ReadTrialInfo(output_path).frame_index;
  TruthSource source;
  auto finish = [&](TruthData truth, const std::string& path, const std::string& how) {
    const bool same_file = Canonical(path) == Canonical(output_path);
    const std::vector<int64_t> have = same_file ? wanted : ReadTrialInfo(path).frame_index;
    if (!same_file) {
      truth.centroid_marker.clear();
      truth.point_marker.clear();
    }
    source.truth = SelectTruthFrames(truth, have, wanted, path);
    source.path = path;
    source.how = how;
    MC_LOG(kInfo) << "truth: " << path << " (" << how << ")";
    return source;
  };

  if (!truth_path.empty()) {
    source.visited.push_back(truth_path);
    std::optional<TruthData> truth = ReadTruth(truth_path);
    if (!truth) {
      throw InputError(truth_path, "/truth", "the file given with --truth holds no ground truth",
                       "give a file written by mc-synth, which carries /truth");
    }
    return finish(std::move(*truth), truth_path, "--truth");
  }

  // Breadth first through the provenance, the scored file first.
  std::deque<std::string> queue = {output_path};
  std::set<std::string> seen = {Canonical(output_path)};
  std::vector<std::string> notes;  // what was found on the way, for the error
  while (!queue.empty()) {
    const std::string path = queue.front();
    queue.pop_front();
    source.visited.push_back(path);
    Provenance provenance;
    std::optional<TruthData> truth;
    if (path == output_path) {
      truth = ReadTruth(path);  // errors in the scored file itself are the user's problem
      provenance = ReadProvenance(path);
    } else {
      try {
        h5::File file = h5::File::Open(path);
        truth = ReadTruth(file);
        provenance = ReadProvenance(file);
      } catch (const InputError& e) {
        MC_LOG(kDebug) << "truth search: passing over " << path << ": " << e.what();
        notes.push_back(path + " (not a stage file)");
        continue;
      }
    }
    if (truth) {
      return finish(std::move(*truth), path,
                    path == output_path ? "the file itself" : "provenance");
    }
    notes.push_back(path +
                    (provenance.inputs.empty() ? " (no /truth, no inputs)" : " (no /truth)"));
    for (const std::string& input : provenance.inputs) {
      const std::string resolved = ResolveInput(input, path);
      if (resolved.empty()) {
        notes.push_back(input + " (named by " + path + ", not found)");
        continue;
      }
      if (seen.insert(Canonical(resolved)).second) queue.push_back(resolved);
    }
  }
  throw InputError(output_path, "root attribute 'inputs'",
                   "no ground truth found: the file has no /truth, and following its provenance "
                   "(attribute 'inputs') found none either; followed: " +
                       JoinVisited(notes),
                   "give the truth with --truth TRUTH.h5 (a file written by mc-synth)");
}

}  // namespace mc
