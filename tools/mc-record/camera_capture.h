#pragma once

// One thread per camera: fires its software triggers on the shared schedule
// (trigger k at start + k / rate), receives its images and hands each to the
// FrameAssembler under its trigger index.
//
// Trigger index of an image. The camera's n-th image (n from the change of
// its frame id since its first image; GigE Vision ids are 16-bit, 1-65535,
// and wrap) belongs to the n-th trigger the camera accepted: with a software
// trigger the recorder keeps the list of accepted triggers, so a trigger the
// camera refused or one the recorder had to skip never shifts later images;
// with a hardware trigger or free-run every pulse counts. An image whose
// trigger was fired after the image arrived (an image lost before the first
// one, say) is placed by its arrival time instead ("resynchronised").

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "tools/mc-record/camera_device.h"
#include "tools/mc-record/frame_assembler.h"
#include "tools/mc-record/record_config.h"

namespace mc {

struct CaptureSchedule {
  TriggerMode trigger = TriggerMode::kSoftware;
  double frame_rate_hz = 30.0;
  int64_t frames = 0;  // triggers to fire (frames to take); 0: until stopped
  std::chrono::steady_clock::time_point start;
  // A camera that sends nothing for this long while images are due is lost.
  double camera_timeout_s = 2.0;
};

// Counters of one camera, read by the status display while it runs.
struct CaptureCounters {
  std::atomic<int64_t> images{0};      // handed to the assembler
  std::atomic<int64_t> incomplete{0};  // arrived with lost packets (recorded as missing)
  std::atomic<int64_t> refused{0};     // late or duplicate images
  std::atomic<int64_t> skipped_triggers{0};
  std::atomic<int64_t> resynced{0};
  std::atomic<int64_t> triggers{0};  // triggers fired (software) or images expected
  std::atomic<bool> lost{false};
};

class CameraCapture {
 public:
  CameraCapture(int index, std::string id, CameraDevice* device, FrameAssembler* assembler,
                const CaptureSchedule& schedule, const std::atomic<bool>* stop);
  ~CameraCapture();

  void Start();
  void Join();

  const std::string& id() const { return id_; }
  const CaptureCounters& counters() const { return counters_; }
  // Why the camera was lost (empty when it was not).
  const std::string& lost_reason() const { return lost_reason_; }
  // The first trigger index the camera missed for being lost (valid when lost).
  int64_t lost_at() const { return lost_at_; }
  // The thread has ended (its last images are in).
  bool finished() const { return finished_.load(); }
  // Triggers fired so far: the end of the recording for the assembler.
  int64_t triggers_fired() const { return counters_.triggers.load(); }

 private:
  void Run();
  // Handles images until `deadline` (or, with `until_images_in`, until every
  // accepted trigger has its image); `draining`: after the last trigger (no
  // stop check, no loss by silence).
  void ReceiveUntil(std::chrono::steady_clock::time_point deadline, bool draining,
                    bool until_images_in);
  void Handle(ArvBuffer* buffer);
  void Lose(const std::string& reason);
  int64_t TriggerOfImage(int64_t n) const;
  bool AllImagesIn() const;

  int index_;
  std::string id_;
  CameraDevice* device_;
  FrameAssembler* assembler_;
  CaptureSchedule schedule_;
  const std::atomic<bool>* stop_;
  std::thread thread_;
  CaptureCounters counters_;
  std::string lost_reason_;
  int64_t lost_at_ = 0;
  std::atomic<bool> finished_{false};

  // accepted_[n % size]: the trigger index of the n-th trigger the camera took,
  // fired_at_ns_ the realtime clock when it was fired.
  std::vector<int64_t> accepted_, fired_at_ns_;
  int64_t accepted_count_ = 0;
  bool have_first_ = false;
  uint64_t last_frame_id_ = 0;
  int64_t last_n_ = -1;  // image number of the last image
  std::chrono::steady_clock::time_point last_image_time_;
};

}  // namespace mc
