#pragma once

// Matches the cameras' images by trigger index: a fixed ring of frames, each
// holding one slot per camera, filled by the capture threads in any order and
// taken oldest first by the writer thread. A frame is ready when every camera
// has delivered it or moved past it (a camera's images arrive in order), when
// the ring is full: a camera lags the newest frame by the whole ring (it is
// then missing in the oldest frame, so one slow or dead camera never stalls
// the others for longer than the ring spans; size the ring to 1-2 s so that
// images late by a few periods still find their frame), or at the end. Images
// that come after their frame was taken are refused ("late"), so frames never
// shift between cameras; a camera that was that late is matched again from
// its next image still inside the ring. No allocation after construction.

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <vector>

#include "formats/stage/trial_info.h"

typedef struct _ArvBuffer ArvBuffer;

namespace mc {

struct CameraSlot {
  ArvBuffer* buffer = nullptr;  // nullptr: missing
  int64_t device_timestamp_ns = 0;
  int64_t host_timestamp_ns = 0;
};

struct AssembledFrame {
  int64_t index = 0;  // the trigger index (frame_index in the file)
  std::vector<CameraSlot> cameras;
};

class FrameAssembler {
 public:
  static constexpr int64_t kUnbounded = INT64_MAX;

  FrameAssembler(int num_cameras, int ring_frames);

  // A camera's image of frame `index`. False when it is not taken (late,
  // duplicate, or after the end): the caller gives the buffer back. Blocks
  // while the ring is full (the writer is behind).
  bool Deliver(int camera, int64_t index, const CameraSlot& slot);
  // The camera will deliver nothing more (lost, or done). A camera that is
  // done passes `triggered`, the frames it was triggered for: the recording
  // ends at the fewest of those (a stop reaches the cameras at slightly
  // different triggers), so the frames from there on wait for Finish() and
  // are never written with the cameras that stopped before them missing. A
  // lost camera passes nothing: the others go on without it.
  void CloseCamera(int camera, int64_t triggered = kUnbounded);
  // No frame at or after `end_index` will be written; the writer drains the
  // rest. Call after every capture thread has ended.
  void Finish(int64_t end_index);

  // Writer thread: the oldest frame, once ready; nullptr when finished and
  // drained. The frame stays valid until ReleaseOldest().
  const AssembledFrame* TakeOldest();
  void ReleaseOldest();

  // After the writer has ended: hands every image still in the ring (frames
  // after the end, or the frame a failed write held) to `give_back`.
  void ReturnUnwritten(const std::function<void(int camera, ArvBuffer* buffer)>& give_back);

  // Frames delivered but not yet written (for the live status).
  int64_t Depth() const;
  // Frames written while at least one camera still lagged behind them.
  int64_t forced() const;

 private:
  bool OldestReady() const;
  AssembledFrame& Slot(int64_t index) { return ring_[index % ring_.size()]; }

  mutable std::mutex mutex_;
  std::condition_variable writer_wakeup_, capture_wakeup_;
  std::vector<AssembledFrame> ring_;
  std::vector<int64_t> horizon_;     // per camera: all frames before it are decided
  int64_t oldest_ = 0;               // the oldest frame not yet released
  int64_t newest_ = 0;               // one past the highest delivered index
  int64_t closed_end_ = kUnbounded;  // fewest frames a finished camera was triggered for
  bool taking_ = false;              // the writer holds `oldest_`
  bool finished_ = false;
  int64_t end_index_ = 0;
  int64_t forced_ = 0;
};

}  // namespace mc
