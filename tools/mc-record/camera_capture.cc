#include "tools/mc-record/camera_capture.h"

#include <arv.h>
#include <pthread.h>
#include <time.h>

#include <algorithm>

#include "core/util/log.h"

namespace mc {
namespace {

using Clock = std::chrono::steady_clock;

// Triggers in flight that a camera's images can still refer to.
constexpr int64_t kAcceptedRing = 1 << 16;

int64_t RealtimeNs() {
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  return static_cast<int64_t>(now.tv_sec) * 1000000000LL + now.tv_nsec;
}

// Images between two frame ids: GigE Vision's 16-bit block ids run 1..65535
// and wrap to 1 (0 is never used); larger ids (GigE Vision 2 extended ids)
// simply count.
int64_t FrameIdStep(uint64_t previous, uint64_t current) {
  if (previous <= 65535 && current <= 65535 && previous > 0 && current > 0) {
    return (static_cast<int64_t>(current) - static_cast<int64_t>(previous) + 65535) % 65535;
  }
  return static_cast<int64_t>(current - previous);
}

}  // namespace

CameraCapture::CameraCapture(int index, std::string id, CameraDevice* device,
                             FrameAssembler* assembler, const CaptureSchedule& schedule,
                             const std::atomic<bool>* stop)
    : index_(index),
      id_(std::move(id)),
      device_(device),
      assembler_(assembler),
      schedule_(schedule),
      stop_(stop),
      accepted_(kAcceptedRing),
      fired_at_ns_(kAcceptedRing) {}

CameraCapture::~CameraCapture() { Join(); }

void CameraCapture::Start() {
  thread_ = std::thread([this] {
    // Named, so that per-thread CPU (top -H, bench/record) tells them apart.
    pthread_setname_np(pthread_self(), ("cap-" + id_).substr(0, 15).c_str());
    Run();
  });
}

void CameraCapture::Join() {
  if (thread_.joinable()) thread_.join();
}

void CameraCapture::Lose(const std::string& reason) {
  if (counters_.lost.exchange(true)) return;
  lost_reason_ = reason;
  lost_at_ = std::max<int64_t>(0, last_n_ < 0 ? 0 : TriggerOfImage(last_n_) + 1);
  MC_LOG(kWarning) << id_ << " (" << device_->device_id() << ") lost: " << reason
                   << "; its frames from " << lost_at_ << " on are recorded as missing";
}

int64_t CameraCapture::TriggerOfImage(int64_t n) const {
  if (schedule_.trigger != TriggerMode::kSoftware) return n;
  return accepted_[n % kAcceptedRing];
}

bool CameraCapture::AllImagesIn() const {
  const int64_t expected =
      schedule_.trigger == TriggerMode::kSoftware ? accepted_count_ : schedule_.frames;
  return last_n_ + 1 >= expected;
}

void CameraCapture::Handle(ArvBuffer* buffer) {
  last_image_time_ = Clock::now();
  const uint64_t frame_id = arv_buffer_get_frame_id(buffer);
  const int64_t host_ns = static_cast<int64_t>(arv_buffer_get_system_timestamp(buffer));
  int64_t n = have_first_ ? last_n_ + FrameIdStep(last_frame_id_, frame_id) : 0;
  if (have_first_ && n <= last_n_) n = last_n_ + 1;  // a repeated id: take it as the next image
  have_first_ = true;
  last_frame_id_ = frame_id;
  if (schedule_.trigger == TriggerMode::kSoftware) {
    // An image cannot precede its trigger: place it by its arrival instead.
    if (n >= accepted_count_ || fired_at_ns_[n % kAcceptedRing] > host_ns) {
      int64_t m = std::min(n, accepted_count_ - 1);
      while (m > last_n_ + 1 && m > accepted_count_ - kAcceptedRing &&
             fired_at_ns_[m % kAcceptedRing] > host_ns) {
        --m;
      }
      if (m != n) counters_.resynced.fetch_add(1);
      n = std::max<int64_t>(m, last_n_ + 1);
    }
  }
  last_n_ = n;
  const int64_t index = TriggerOfImage(n);
  const bool past_end = schedule_.frames > 0 && index >= schedule_.frames;
  if (arv_buffer_get_status(buffer) != ARV_BUFFER_STATUS_SUCCESS || past_end) {
    if (!past_end) counters_.incomplete.fetch_add(1);
    device_->PushBuffer(buffer);
    return;
  }
  CameraSlot slot;
  slot.buffer = buffer;
  slot.device_timestamp_ns = static_cast<int64_t>(arv_buffer_get_timestamp(buffer));
  slot.host_timestamp_ns = host_ns;
  if (assembler_->Deliver(index_, index, slot)) {
    counters_.images.fetch_add(1);
  } else {
    counters_.refused.fetch_add(1);
    device_->PushBuffer(buffer);
  }
}

void CameraCapture::ReceiveUntil(Clock::time_point deadline, bool draining, bool until_images_in) {
  while (draining || !stop_->load()) {
    if (until_images_in && AllImagesIn()) return;
    const auto now = Clock::now();
    if (now >= deadline) return;
    const auto wait = std::chrono::duration_cast<std::chrono::microseconds>(deadline - now);
    // Short waits, so that a stop request is seen within 50 ms.
    ArvBuffer* buffer = device_->PopBuffer(std::min<int64_t>(wait.count(), 50000));
    if (buffer != nullptr) Handle(buffer);
    const bool waiting = !AllImagesIn();
    const double silent_s = std::chrono::duration<double>(Clock::now() - last_image_time_).count();
    if (!draining && waiting && silent_s > schedule_.camera_timeout_s) {
      Lose("no image for " + std::to_string(static_cast<int>(silent_s * 1000)) + " ms");
      return;
    }
  }
}

void CameraCapture::Run() {
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / schedule_.frame_rate_hz));
  last_image_time_ = Clock::now();
  if (schedule_.trigger == TriggerMode::kSoftware) {
    // One trigger in flight per camera: a camera still busy with the last
    // one may merge two triggers into one image (Aravis's fake camera does;
    // real cameras ignore a trigger during readout), and from then on the
    // image count would put every image in the wrong frame. So the next
    // trigger waits for the last image, up to two periods, and is skipped
    // (the frame missing for this camera) if it is still out; a camera whose
    // images stop altogether is lost after camera_timeout_s.
    const auto in_flight_wait =
        std::max<Clock::duration>(2 * period, std::chrono::milliseconds(100));
    for (int64_t k = 0; schedule_.frames == 0 || k < schedule_.frames; ++k) {
      const auto due = schedule_.start + k * period;
      ReceiveUntil(due, false, false);
      if (!AllImagesIn()) ReceiveUntil(due + in_flight_wait, false, true);
      if (stop_->load() || counters_.lost.load()) break;
      counters_.triggers.store(k + 1);
      if (!AllImagesIn() || Clock::now() > due + 3 * period) {
        // The last image is still out, or far behind the schedule (the
        // machine is overloaded): skip this frame so that the images keep
        // their frames and the recording catches up.
        counters_.skipped_triggers.fetch_add(1);
        continue;
      }
      accepted_[accepted_count_ % kAcceptedRing] = k;
      fired_at_ns_[accepted_count_ % kAcceptedRing] = RealtimeNs();
      std::string problem;
      if (!device_->SoftwareTrigger(&problem)) {
        Lose("the software trigger failed: " + problem);
        break;
      }
      if (accepted_count_ == 0) last_image_time_ = Clock::now();
      ++accepted_count_;
    }
  } else {
    // Hardware trigger or free-run: images come on the camera's own clock.
    while (!stop_->load() && !counters_.lost.load() &&
           (schedule_.frames == 0 || last_n_ + 1 < schedule_.frames)) {
      ReceiveUntil(Clock::now() + std::chrono::milliseconds(100), false, false);
      counters_.triggers.store(std::max<int64_t>(counters_.triggers.load(), last_n_ + 1));
    }
  }
  // The last images (also after a stop request): what is still in flight.
  if (!counters_.lost.load()) {
    const auto drain_until =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                           std::min(schedule_.camera_timeout_s, 1.0)));
    while (!AllImagesIn() && Clock::now() < drain_until) {
      ReceiveUntil(drain_until, true, true);
    }
  }
  MC_LOG(kDebug) << id_ << ": " << counters_.triggers.load() << " triggers, " << accepted_count_
                 << " taken, " << last_n_ + 1 << " images"
                 << (counters_.lost.load() ? ", lost" : "");
  assembler_->CloseCamera(
      index_, counters_.lost.load() ? FrameAssembler::kUnbounded : counters_.triggers.load());
  finished_.store(true);
}

}  // namespace mc
