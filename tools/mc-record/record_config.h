#pragma once

// The studio file of mc-record (YAML, `format: mc.record`): which cameras,
// how each is set up, how they are triggered. Read strictly: unknown or
// repeated keys, wrong types and impossible values are InputErrors naming the
// file and the line (tools/mc-record/README.md shows every key).

#include <optional>
#include <string>
#include <vector>

#include "formats/stage/frames_file.h"

namespace mc {

enum class TriggerMode {
  kSoftware,  // the recorder fires every camera for every frame
  kHardware,  // an external pulse on `trigger_line` of every camera
  kFreeRun,   // each camera runs on its own clock at frame_rate_hz (not in sync)
};

// How the config names a device: its Aravis id, its serial or its address.
enum class DeviceKey { kDeviceId, kSerial, kAddress };

struct CameraSettings {
  std::optional<double> exposure_us;
  std::optional<double> gain;
  std::string pixel_format = "Mono8";  // Mono8 or Mono16
  // Region of interest, px; width 0: the full sensor.
  int roi_x = 0, roi_y = 0, roi_width = 0, roi_height = 0;
  int packet_size = 0;          // GigE Vision stream packet bytes; 0: keep the camera's
  int socket_buffer_bytes = 0;  // receive socket buffer; 0: Aravis's automatic size
};

struct CameraConfig {
  std::string id;  // the name in the output file (the calibration's camera id)
  DeviceKey key = DeviceKey::kDeviceId;
  std::string device;  // the Aravis device id, serial or IPv4 address
  CameraSettings settings;
  int line = 0;  // 1-based line of the camera in the config (for errors)
};

struct RecordConfig {
  std::string path;  // the config file
  double frame_rate_hz = 30.0;
  TriggerMode trigger = TriggerMode::kSoftware;
  std::string trigger_line = "Line1";  // hardware trigger input
  std::string calibration_path;        // resolved against the config's directory; may be empty
  // How images are stored (none | deflate | lz4) and --sparse's threshold;
  // unset: mc-record's options decide (the command line wins when given).
  std::optional<FrameCompression> compression;
  std::optional<int> sparse_threshold;
  int buffers_per_camera = 0;  // stream buffers per camera; 0: 1.5 s worth (>= 24)
  std::vector<CameraConfig> cameras;

  // "cam02 (studio.yaml line 14)" for messages.
  std::string Describe(const CameraConfig& camera) const;
  int EffectiveBuffers() const;
};

RecordConfig ReadRecordConfig(const std::string& path);
RecordConfig ParseRecordConfig(const std::string& text, const std::string& source_name,
                               const std::string& base_directory);

const char* TriggerModeName(TriggerMode mode);

}  // namespace mc
