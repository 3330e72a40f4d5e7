#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mc {

namespace h5 {
class File;
}  // namespace h5

// What every stage file carries about its trial (formats/SPEC.md, "Trial"):
// root attribute frame_rate_hz, datasets /frame_index, /calibration, /model.
struct TrialInfo {
  double frame_rate_hz = 0.0;
  // Per frame: the frame's number in the recording. Strictly increasing; need
  // not start at 0 (a trimmed trial) nor be contiguous (dropped frames).
  std::vector<int64_t> frame_index;
  // The camera calibration (formats/SPEC.md, mc.calibration) as YAML text;
  // empty when not known yet.
  std::string calibration_yaml;
  // The subject model (mc.model) as YAML text; empty when not known yet.
  std::string model_yaml;
};

// The state of one camera in one frame, wherever a file records it per
// camera-frame (frames, centroids).
enum class FrameStatus : uint8_t {
  kOk = 0,
  kMissing = 1,     // no image arrived
  kIncomplete = 2,  // the image arrived with lost packets
};
inline constexpr uint8_t kMaxFrameStatus = 2;

// [begin, end) into one of a file's flat arrays (CSR rows).
struct IndexRange {
  int64_t begin = 0;
  int64_t end = 0;
  int64_t size() const { return end - begin; }
  bool empty() const { return begin == end; }
};

// The trial info of any stage file (any kind; the file's kind and version are
// checked). Throws InputError naming the file and dataset.
TrialInfo ReadTrialInfo(const std::string& path);
TrialInfo ReadTrialInfo(const h5::File& file);

}  // namespace mc
