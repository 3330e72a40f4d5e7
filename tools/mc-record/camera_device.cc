#include "tools/mc-record/camera_device.h"

#include <arv.h>

#include <cstdio>

#include "core/util/error.h"
#include "core/util/log.h"

namespace mc {
namespace {

std::string Text(const char* text) { return text != nullptr ? text : ""; }

// Takes (and frees) a GError's message.
std::string TakeMessage(GError** error) {
  std::string message = Text((*error)->message);
  g_clear_error(error);
  return message;
}

const DeviceInfo* FindDevice(const CameraConfig& camera, const std::vector<DeviceInfo>& devices) {
  for (const DeviceInfo& device : devices) {
    const std::string& field = camera.key == DeviceKey::kDeviceId ? device.id
                               : camera.key == DeviceKey::kSerial ? device.serial
                                                                  : device.address;
    if (field == camera.device) return &device;
  }
  return nullptr;
}

const char* KeyName(DeviceKey key) {
  return key == DeviceKey::kDeviceId ? "device" : key == DeviceKey::kSerial ? "serial" : "address";
}

}  // namespace

std::vector<DeviceInfo> ListDevices() {
  arv_update_device_list();
  std::vector<DeviceInfo> devices;
  const unsigned count = arv_get_n_devices();
  for (unsigned i = 0; i < count; ++i) {
    devices.push_back({Text(arv_get_device_id(i)), Text(arv_get_device_vendor(i)),
                       Text(arv_get_device_model(i)), Text(arv_get_device_serial_nbr(i)),
                       Text(arv_get_device_address(i)), Text(arv_get_device_protocol(i))});
  }
  return devices;
}

std::string DeviceTable(const std::vector<DeviceInfo>& devices) {
  std::string table;
  for (const DeviceInfo& d : devices) {
    table += d.id + "\t" + d.vendor + "\t" + d.model + "\t" + d.serial + "\t" + d.address + "\t" +
             d.protocol + "\n";
  }
  return table;
}

void CameraDevice::Fail(const std::string& what, const std::string& message,
                        const std::string& remedy) const {
  throw InputError(config_path_, where_, what + ": " + message, remedy);
}

CameraDevice::CameraDevice(const RecordConfig& config, const CameraConfig& camera,
                           const std::vector<DeviceInfo>& devices, int buffers)
    : config_path_(config.path) {
  where_ = "line " + std::to_string(camera.line) + ", camera '" + camera.id + "'";
  // An address is opened directly (GigE Vision unicast), without discovery:
  // Aravis lists one device per id, so two cameras of one serial (fake
  // cameras of parallel tests) would hide each other there.
  if (camera.key == DeviceKey::kAddress) {
    device_id_ = camera.device;
  } else {
    const DeviceInfo* device = FindDevice(camera, devices);
    if (device == nullptr) {
      std::string found;
      for (const DeviceInfo& d : devices) {
        found += "\n  " + d.id + " (serial " + d.serial + ", address " + d.address + ")";
      }
      throw InputError(config.path, where_,
                       std::string("no camera with ") + KeyName(camera.key) + " '" + camera.device +
                           "' was found; " + std::to_string(devices.size()) + " found" +
                           (devices.empty() ? "" : ":" + found),
                       "check the camera's power, network and address, or correct the config "
                       "(mc-record --list shows what is found)");
    }
    device_id_ = device->id;
  }
  GError* error = nullptr;
  camera_ = arv_camera_new(device_id_.c_str(), &error);
  if (camera_ == nullptr) {
    const std::string message = error ? TakeMessage(&error) : "unknown error";
    if (camera.key == DeviceKey::kAddress) {
      throw InputError(config.path, where_,
                       "no camera with address '" + camera.device + "' answers (" + message + ")",
                       "check the camera's power, network and address, or correct the config "
                       "(mc-record --list shows what is found)");
    }
    Fail("cannot open " + device_id_, message, "make sure no other program controls the camera");
  }
  if (camera.key == DeviceKey::kAddress) {
    const char* id = arv_camera_get_device_id(camera_, &error);
    if (error != nullptr) g_clear_error(&error);
    if (id != nullptr) device_id_ = std::string(id) + " at " + camera.device;
  }
  const CameraSettings& s = camera.settings;
  auto check = [&](const std::string& what, const std::string& remedy) {
    if (error != nullptr) Fail(what, TakeMessage(&error), remedy);
  };
  arv_camera_set_acquisition_mode(camera_, ARV_ACQUISITION_MODE_CONTINUOUS, &error);
  check("cannot set continuous acquisition", "check the camera supports it");
  arv_camera_set_pixel_format_from_string(camera_, s.pixel_format.c_str(), &error);
  check("cannot set pixel_format " + s.pixel_format, "choose a format the camera offers");
  if (s.roi_width > 0) {
    arv_camera_set_region(camera_, s.roi_x, s.roi_y, s.roi_width, s.roi_height, &error);
    check("cannot set roi", "choose a region inside the sensor");
  }
  if (s.exposure_us) {
    arv_camera_set_exposure_time(camera_, *s.exposure_us, &error);
    check("cannot set exposure_us", "choose an exposure the camera accepts");
  }
  if (s.gain) {
    arv_camera_set_gain(camera_, *s.gain, &error);
    check("cannot set gain", "choose a gain the camera accepts");
  }
  switch (config.trigger) {
    case TriggerMode::kSoftware:
      arv_camera_set_trigger(camera_, "Software", &error);
      check("cannot set a software trigger", "use trigger: hardware or free_run");
      break;
    case TriggerMode::kHardware:
      arv_camera_set_trigger(camera_, config.trigger_line.c_str(), &error);
      check("cannot set the hardware trigger on " + config.trigger_line,
            "name an input line the camera has (trigger_line)");
      break;
    case TriggerMode::kFreeRun:
      arv_camera_clear_triggers(camera_, &error);
      check("cannot clear the triggers", "check the camera's trigger settings");
      arv_camera_set_frame_rate(camera_, config.frame_rate_hz, &error);
      check("cannot set the frame rate", "choose a frame_rate_hz the camera reaches");
      break;
  }
  if (arv_camera_is_gv_device(camera_) && s.packet_size > 0) {
    arv_camera_gv_set_packet_size(camera_, s.packet_size, &error);
    check("cannot set packet_size", "choose a packet size the network path carries (MTU)");
  }
  int x = 0, y = 0;
  arv_camera_get_region(camera_, &x, &y, &width_, &height_, &error);
  check("cannot read the region", "check the camera");
  const std::string format = Text(arv_camera_get_pixel_format_as_string(camera_, &error));
  check("cannot read the pixel format", "check the camera");
  bit_depth_ = format == "Mono8" ? 8 : 16;
  payload_ = arv_camera_get_payload(camera_, &error);
  check("cannot read the payload size", "check the camera");
  if (payload_ != static_cast<size_t>(width_) * height_ * (bit_depth_ / 8)) {
    Fail("unexpected payload",
         std::to_string(payload_) + " bytes for " + std::to_string(width_) + "x" +
             std::to_string(height_) + " " + format,
         "disable chunk data and padding on the camera");
  }
  stream_ = arv_camera_create_stream(camera_, nullptr, nullptr, &error);
  if (stream_ == nullptr) {
    Fail("cannot create the stream", error ? TakeMessage(&error) : "unknown error",
         "check the network interface and firewall (GVSP over UDP)");
  }
  if (ARV_IS_GV_STREAM(stream_)) {
    if (s.socket_buffer_bytes > 0) {
      g_object_set(stream_, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED,
                   "socket-buffer-size", s.socket_buffer_bytes, nullptr);
    }
  }
  // The pool: allocated once, recycled by PushBuffer (no allocation per frame).
  for (int i = 0; i < buffers; ++i)
    arv_stream_push_buffer(stream_, arv_buffer_new(payload_, nullptr));
  MC_LOG(kDebug) << camera.id << ": " << device_id_ << ", " << width_ << "x" << height_ << " "
                 << format << ", " << buffers << " buffers";
}

CameraDevice::~CameraDevice() {
  StopAcquisition();
  if (stream_ != nullptr) {
    // Stops the receiving thread before the buffers go away.
    arv_stream_set_emit_signals(stream_, FALSE);
    g_object_unref(stream_);
  }
  if (camera_ != nullptr) g_object_unref(camera_);
}

void CameraDevice::StartAcquisition() {
  GError* error = nullptr;
  arv_camera_start_acquisition(camera_, &error);
  if (error != nullptr) {
    Fail("cannot start the acquisition", TakeMessage(&error), "check the camera");
  }
  acquiring_ = true;
}

void CameraDevice::StopAcquisition() {
  if (!acquiring_) return;
  acquiring_ = false;
  GError* error = nullptr;
  arv_camera_stop_acquisition(camera_, &error);
  if (error != nullptr) {
    MC_LOG(kDebug) << where_ << ": stopping the acquisition failed: " << TakeMessage(&error);
  }
}

bool CameraDevice::SoftwareTrigger(std::string* problem) {
  GError* error = nullptr;
  arv_camera_software_trigger(camera_, &error);
  if (error == nullptr) return true;
  *problem = TakeMessage(&error);
  return false;
}

ArvBuffer* CameraDevice::PopBuffer(uint64_t timeout_us) {
  return arv_stream_timeout_pop_buffer(stream_, timeout_us);
}

void CameraDevice::PushBuffer(ArvBuffer* buffer) { arv_stream_push_buffer(stream_, buffer); }

StreamStatistics CameraDevice::Statistics() const {
  StreamStatistics statistics;
  guint64 completed = 0, failures = 0, underruns = 0;
  arv_stream_get_statistics(stream_, &completed, &failures, &underruns);
  statistics.completed = completed;
  statistics.failures = failures;
  statistics.underruns = underruns;
  return statistics;
}

}  // namespace mc
