#pragma once

// A test bed without hardware: Aravis GigE Vision fake cameras on loopback
// addresses that serve the images of a frames file (e.g. an mc-synth trial),
// one image per trigger, so that mc-record can be tested over real GVCP/GVSP.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace mc {

struct FakeCamerasOptions {
  std::string frames_path;           // the images to serve (mc.frames)
  std::vector<std::string> cameras;  // camera ids of the file to serve; empty: all
  // One IPv4 address per camera, each owned by the host (`ip addr add
  // 127.0.0.N/32 dev lo`). Empty: `first_address` and the ones after it.
  std::vector<std::string> addresses;
  std::string first_address = "127.0.0.2";
  // Prepended to each camera id to make its serial (at most 15 characters in
  // all), so that several beds running at once have distinct device ids.
  std::string serial_prefix;
  int64_t max_frames = 1000;  // images kept in memory per camera (from the first)
  // How often each fake camera looks for a software trigger (Aravis's fake
  // camera checks at this rate only; triggers closer together are merged).
  // Keep it a few times the frame rate, no more: while streaming, Aravis's
  // camera thread spins through the last millisecond before each check, so
  // at 2000 Hz every camera burns a whole core (10 cameras at 30 fps lost
  // half their frames on 2 cores; at 100 Hz none).
  double trigger_poll_hz = 100.0;
  // When asked for one image more than this, the process kills itself with
  // SIGKILL (0: never): a camera that dies mid-capture after exactly this
  // many images.
  int64_t kill_after_frames = 0;

  // Throws OptionsError naming the field and the rule it breaks.
  void Validate() const;
};

// One served camera, as a recorder finds it.
struct FakeCameraInfo {
  std::string id;         // the frames file's camera id
  std::string serial;     // serial_prefix + id
  std::string address;    // its IPv4 address
  std::string device_id;  // the Aravis device id ("Aravis-Fake-<serial>")
  int width = 0, height = 0, bit_depth = 8;
};

// Starts the cameras on construction; they serve until the object is
// destroyed. Image n (0-based, counted per camera from the start of the
// process) is the file's frame n modulo the frames kept: the recorder's n-th
// trigger gets frame n. Throws InputError for an unreadable file, an unknown
// camera id or an address the host does not own.
class FakeCameras {
 public:
  explicit FakeCameras(const FakeCamerasOptions& options);
  ~FakeCameras();
  FakeCameras(const FakeCameras&) = delete;
  FakeCameras& operator=(const FakeCameras&) = delete;

  const std::vector<FakeCameraInfo>& cameras() const;
  // Images served so far by camera `index`.
  int64_t served(int index) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mc
