#include "tools/mc-record/frame_assembler.h"

#include <algorithm>
#include <limits>

#include "core/util/error.h"

namespace mc {
namespace {
constexpr int64_t kClosed = std::numeric_limits<int64_t>::max();
}  // namespace

FrameAssembler::FrameAssembler(int num_cameras, int ring_frames)
    : ring_(ring_frames), horizon_(num_cameras, 0) {
  MC_CHECK(num_cameras > 0 && ring_frames >= 2) << num_cameras << " cameras, ring " << ring_frames;
  for (int64_t i = 0; i < ring_frames; ++i) {
    ring_[i].index = i;
    ring_[i].cameras.resize(num_cameras);
  }
}

bool FrameAssembler::Deliver(int camera, int64_t index, const CameraSlot& slot) {
  std::unique_lock<std::mutex> lock(mutex_);
  const int64_t size = static_cast<int64_t>(ring_.size());
  if (index >= oldest_ + size) {
    // A camera's images come in trigger order: it has nothing for the frames
    // before this one. Say so before waiting for room, or a camera that
    // skipped the oldest frames holds them while every capture waits here.
    horizon_[camera] = std::max(horizon_[camera], index);
    writer_wakeup_.notify_one();
  }
  capture_wakeup_.wait(lock, [&] { return finished_ || index < oldest_ + size; });
  if (finished_ || index < oldest_ || (index == oldest_ && taking_)) return false;
  AssembledFrame& frame = Slot(index);
  MC_CHECK(frame.index == index) << "ring slot holds " << frame.index << ", not " << index;
  if (frame.cameras[camera].buffer != nullptr) return false;
  frame.cameras[camera] = slot;
  horizon_[camera] = std::max(horizon_[camera], index + 1);
  newest_ = std::max(newest_, index + 1);
  writer_wakeup_.notify_one();
  return true;
}

void FrameAssembler::CloseCamera(int camera, int64_t triggered) {
  std::lock_guard<std::mutex> lock(mutex_);
  horizon_[camera] = kClosed;
  closed_end_ = std::min(closed_end_, triggered);
  writer_wakeup_.notify_one();
}

void FrameAssembler::Finish(int64_t end_index) {
  std::lock_guard<std::mutex> lock(mutex_);
  finished_ = true;
  end_index_ = std::max(end_index, oldest_);
  writer_wakeup_.notify_all();
  capture_wakeup_.notify_all();
}

bool FrameAssembler::OldestReady() const {
  if (finished_) return oldest_ < end_index_;
  if (oldest_ >= newest_) return false;      // nothing delivered for it yet
  if (oldest_ >= closed_end_) return false;  // past where a camera stopped: Finish decides
  // A camera may lag the newest frame by the whole ring (its images late by
  // up to the ring's span, e.g. under a loaded CPU) before the oldest frame
  // goes without it: the ring is then full and the camera ahead needs room.
  if (newest_ - oldest_ >= static_cast<int64_t>(ring_.size())) return true;
  for (int64_t horizon : horizon_) {
    if (horizon <= oldest_) return false;
  }
  return true;
}

const AssembledFrame* FrameAssembler::TakeOldest() {
  std::unique_lock<std::mutex> lock(mutex_);
  writer_wakeup_.wait(lock, [&] { return OldestReady() || (finished_ && oldest_ >= end_index_); });
  if (!OldestReady()) return nullptr;
  if (!finished_) {
    for (int64_t horizon : horizon_) {
      if (horizon <= oldest_) {
        ++forced_;
        break;
      }
    }
  }
  taking_ = true;
  return &Slot(oldest_);
}

void FrameAssembler::ReleaseOldest() {
  std::lock_guard<std::mutex> lock(mutex_);
  MC_CHECK(taking_) << "ReleaseOldest without TakeOldest";
  AssembledFrame& frame = Slot(oldest_);
  for (CameraSlot& slot : frame.cameras) slot = CameraSlot();
  frame.index = oldest_ + static_cast<int64_t>(ring_.size());
  ++oldest_;
  taking_ = false;
  capture_wakeup_.notify_all();
}

void FrameAssembler::ReturnUnwritten(
    const std::function<void(int camera, ArvBuffer* buffer)>& give_back) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (AssembledFrame& frame : ring_) {
    for (size_t c = 0; c < frame.cameras.size(); ++c) {
      if (frame.cameras[c].buffer != nullptr)
        give_back(static_cast<int>(c), frame.cameras[c].buffer);
      frame.cameras[c] = CameraSlot();
    }
  }
}

int64_t FrameAssembler::Depth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::max<int64_t>(0, newest_ - oldest_);
}

int64_t FrameAssembler::forced() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return forced_;
}

}  // namespace mc
