#include "tools/mc-record/record_config.h"

#include <arpa/inet.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

constexpr int kFormatMajor = 1;

const std::vector<std::string> kTopKeys = {
    "format",  "format_version",  "frame_rate_hz", "trigger",     "trigger_line", "calibration",
    "buffers", "camera_defaults", "cameras",       "compression", "sparse"};
const std::vector<std::string> kSettingKeys = {"exposure_us", "gain",        "pixel_format",
                                               "roi",         "packet_size", "socket_buffer_bytes"};

std::vector<std::string> CameraKeys() {
  std::vector<std::string> keys = {"id", "device", "serial", "address"};
  keys.insert(keys.end(), kSettingKeys.begin(), kSettingKeys.end());
  return keys;
}

int PositiveInt(const yaml::Value& value, int min, int max, const std::string& name) {
  const int number = value.AsInt();
  if (number < min || number > max) {
    value.Fail(name + " is " + std::to_string(number) + ", outside " + std::to_string(min) +
                   " to " + std::to_string(max),
               "write a value in that range");
  }
  return number;
}

// The settings keys present in `map` override `settings`.
void ReadSettings(const yaml::Map& map, CameraSettings* settings) {
  if (map.Has("exposure_us")) {
    const yaml::Value value = map.Get("exposure_us");
    settings->exposure_us = value.AsDouble();
    if (*settings->exposure_us <= 0) {
      value.Fail("exposure_us must be > 0", "write the exposure time in microseconds");
    }
  }
  if (map.Has("gain")) settings->gain = map.Get("gain").AsDouble();
  if (map.Has("pixel_format")) {
    const yaml::Value value = map.Get("pixel_format");
    settings->pixel_format = value.AsString();
    if (settings->pixel_format != "Mono8" && settings->pixel_format != "Mono16") {
      value.Fail("pixel_format '" + settings->pixel_format + "' is not recorded",
                 "write Mono8 or Mono16");
    }
  }
  if (map.Has("roi")) {
    const yaml::Value value = map.Get("roi");
    const std::vector<double> roi = value.AsDoubles(4);
    for (double v : roi) {
      if (v != std::floor(v) || v < 0 || v > 1e6) {
        value.Fail("roi values must be whole pixels >= 0", "write roi: [x, y, width, height]");
      }
    }
    if (roi[2] < 1 || roi[3] < 1) {
      value.Fail("roi width and height must be >= 1", "write roi: [x, y, width, height]");
    }
    settings->roi_x = static_cast<int>(roi[0]);
    settings->roi_y = static_cast<int>(roi[1]);
    settings->roi_width = static_cast<int>(roi[2]);
    settings->roi_height = static_cast<int>(roi[3]);
  }
  if (map.Has("packet_size")) {
    settings->packet_size = PositiveInt(map.Get("packet_size"), 576, 65500, "packet_size");
  }
  if (map.Has("socket_buffer_bytes")) {
    settings->socket_buffer_bytes =
        PositiveInt(map.Get("socket_buffer_bytes"), 65536, 1 << 30, "socket_buffer_bytes");
  }
}

CameraConfig ReadCamera(const yaml::Value& item, int index, const CameraSettings& defaults,
                        const std::map<std::string, int>& seen) {
  const yaml::Value described(&item.source(), item.node(), item.mark(),
                              yaml::ItemName(item, "camera", index, "id"));
  yaml::Map map = described.AsMap(CameraKeys());
  CameraConfig camera;
  camera.line = item.mark().line + 1;
  const yaml::Value id = map.Required("id", "name the camera as the calibration does: id: cam01");
  camera.id = id.AsName();
  map.set_what("camera '" + camera.id + "'");
  if (auto it = seen.find(camera.id); it != seen.end()) {
    id.Fail("duplicate camera id '" + camera.id + "' (first at line " + std::to_string(it->second) +
                ")",
            "give every camera its own id");
  }
  int keys = 0;
  for (const auto& [key, kind] :
       {std::pair{"device", DeviceKey::kDeviceId}, std::pair{"serial", DeviceKey::kSerial},
        std::pair{"address", DeviceKey::kAddress}}) {
    if (!map.Has(key)) continue;
    ++keys;
    const yaml::Value value = map.Get(key);
    if (keys > 1) {
      value.Fail("camera '" + camera.id + "' is named by more than one of device, serial, address",
                 "keep one of them");
    }
    camera.key = kind;
    camera.device = value.AsName();
    if (kind == DeviceKey::kAddress) {
      in_addr parsed{};
      if (inet_pton(AF_INET, camera.device.c_str(), &parsed) != 1) {
        value.Fail("'" + camera.device + "' is not an IPv4 address", "write e.g. 192.168.1.20");
      }
    }
  }
  if (keys == 0) {
    map.self().Fail("camera '" + camera.id + "' names no device",
                    "add one of device: <Aravis id> (see mc-record --list), serial: or address:");
  }
  camera.settings = defaults;
  ReadSettings(map, &camera.settings);
  return camera;
}

RecordConfig Parse(const std::string& text, const std::string& source,
                   const std::string& base_directory) {
  const yaml::Node document = yaml::LoadDocument(text, source);
  const yaml::Map top = yaml::DocumentValue(document, &source).AsMap(kTopKeys);
  yaml::CheckFormatHeader(top, "mc.record", kFormatMajor, "an mc-record studio configuration");
  RecordConfig config;
  config.path = source;
  if (top.Has("frame_rate_hz")) {
    const yaml::Value rate = top.Get("frame_rate_hz");
    config.frame_rate_hz = rate.AsDouble();
    if (config.frame_rate_hz <= 0 || config.frame_rate_hz > 10000) {
      rate.Fail("frame_rate_hz must be > 0 and <= 10000", "write the capture rate in Hz");
    }
  }
  if (top.Has("trigger")) {
    const yaml::Value trigger = top.Get("trigger");
    const std::string name = trigger.AsString();
    if (name == "software") {
      config.trigger = TriggerMode::kSoftware;
    } else if (name == "hardware") {
      config.trigger = TriggerMode::kHardware;
    } else if (name == "free_run") {
      config.trigger = TriggerMode::kFreeRun;
    } else {
      trigger.Fail("trigger '" + name + "' is not known", "write software, hardware or free_run");
    }
  }
  if (top.Has("trigger_line")) config.trigger_line = top.Get("trigger_line").AsName();
  if (top.Has("calibration")) {
    std::filesystem::path calibration(top.Get("calibration").AsName());
    if (calibration.is_relative() && !base_directory.empty()) {
      calibration = std::filesystem::path(base_directory) / calibration;
    }
    config.calibration_path = calibration.string();
  }
  if (top.Has("compression")) {
    const yaml::Value value = top.Get("compression");
    const std::string name = value.AsString();
    if (name == "none") {
      config.compression = FrameCompression::kNone;
    } else if (name == "deflate") {
      config.compression = FrameCompression::kDeflate;
    } else if (name == "lz4") {
      config.compression = FrameCompression::kLz4;
    } else {
      value.Fail("compression '" + name + "' is not known", "write none, deflate or lz4");
    }
  }
  if (top.Has("sparse"))
    config.sparse_threshold = PositiveInt(top.Get("sparse"), 0, 65535, "sparse");
  if (top.Has("buffers")) {
    config.buffers_per_camera = PositiveInt(top.Get("buffers"), 4, 100000, "buffers");
  }
  CameraSettings defaults;
  if (top.Has("camera_defaults"))
    ReadSettings(top.Get("camera_defaults").AsMap(kSettingKeys), &defaults);
  const yaml::Value cameras = top.Required("cameras", "add a 'cameras:' list");
  const std::vector<yaml::Value> items = cameras.AsSequence();
  if (items.empty()) cameras.Fail("the configuration has no cameras", "list at least one camera");
  std::map<std::string, int> seen;
  for (const yaml::Value& item : items) {
    CameraConfig camera =
        ReadCamera(item, static_cast<int>(config.cameras.size()) + 1, defaults, seen);
    seen[camera.id] = camera.line;
    config.cameras.push_back(std::move(camera));
  }
  return config;
}

}  // namespace

std::string RecordConfig::Describe(const CameraConfig& camera) const {
  return "camera '" + camera.id + "' (" + path + " line " + std::to_string(camera.line) + ")";
}

int RecordConfig::EffectiveBuffers() const {
  if (buffers_per_camera > 0) return buffers_per_camera;
  // 1.5 s of images (>= 24): the matching ring spans about as long (images
  // that late still find their frame), plus a few for Aravis to fill.
  return std::max(24, static_cast<int>(std::ceil(1.5 * frame_rate_hz)) + 3);
}

const char* TriggerModeName(TriggerMode mode) {
  switch (mode) {
    case TriggerMode::kSoftware:
      return "software";
    case TriggerMode::kHardware:
      return "hardware";
    case TriggerMode::kFreeRun:
      return "free_run";
  }
  return "?";
}

RecordConfig ParseRecordConfig(const std::string& text, const std::string& source_name,
                               const std::string& base_directory) {
  try {
    return Parse(text, source_name, base_directory);
  } catch (const YAML::Exception& e) {
    yaml::ThrowFromYamlException(e, source_name);
  }
}

RecordConfig ReadRecordConfig(const std::string& path) {
  return ParseRecordConfig(yaml::ReadTextFile(path), path,
                           std::filesystem::path(path).parent_path().string());
}

}  // namespace mc
