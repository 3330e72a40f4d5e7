#pragma once

// One GigE Vision (or USB3 Vision) camera through Aravis: discovery, opening
// by id, serial or address, setup from the studio config, a stream with a
// fixed pool of buffers, software triggers. Aravis's GError failures become
// InputErrors that name the config file, the camera and what to do.

#include <cstdint>
#include <string>
#include <vector>

#include "tools/mc-record/record_config.h"

typedef struct _ArvCamera ArvCamera;
typedef struct _ArvStream ArvStream;
typedef struct _ArvBuffer ArvBuffer;

namespace mc {

struct DeviceInfo {
  std::string id, vendor, model, serial, address, protocol;
};

// Every camera Aravis finds now (GigE Vision discovery on every interface,
// loopback included; USB3 Vision).
std::vector<DeviceInfo> ListDevices();
// One line per device, for --list and for "not found" messages.
std::string DeviceTable(const std::vector<DeviceInfo>& devices);

// Counters of one stream (Aravis's own).
struct StreamStatistics {
  uint64_t completed = 0, failures = 0, underruns = 0;
};

class CameraDevice {
 public:
  // Finds the config's device among `devices`, opens and sets it up (pixel
  // format, ROI, exposure, gain, trigger, packet size), creates the stream
  // and queues `buffers` buffers of one image each.
  CameraDevice(const RecordConfig& config, const CameraConfig& camera,
               const std::vector<DeviceInfo>& devices, int buffers);
  ~CameraDevice();
  CameraDevice(const CameraDevice&) = delete;
  CameraDevice& operator=(const CameraDevice&) = delete;

  const std::string& device_id() const { return device_id_; }
  int width() const { return width_; }
  int height() const { return height_; }
  int bit_depth() const { return bit_depth_; }
  size_t payload_bytes() const { return payload_; }

  void StartAcquisition();
  void StopAcquisition();  // never throws (the camera may be gone)
  // False when the camera did not take the trigger (gone, or busy): `problem` says why.
  bool SoftwareTrigger(std::string* problem);
  // The next filled buffer, or nullptr after `timeout_us`.
  ArvBuffer* PopBuffer(uint64_t timeout_us);
  // Gives a buffer back to the stream's pool (any thread).
  void PushBuffer(ArvBuffer* buffer);
  StreamStatistics Statistics() const;

 private:
  void Fail(const std::string& what, const std::string& message, const std::string& remedy) const;

  std::string where_;  // "camera 'cam01' (studio.yaml line 12)"
  std::string config_path_;
  std::string device_id_;
  ArvCamera* camera_ = nullptr;
  ArvStream* stream_ = nullptr;
  int width_ = 0, height_ = 0, bit_depth_ = 8;
  size_t payload_ = 0;
  bool acquiring_ = false;
};

}  // namespace mc
