#include "tools/mc-fake-cameras/fake_cameras.h"

#include <arpa/inet.h>
#include <arv.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cstring>

#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "formats/stage/frames_file.h"

namespace mc {
namespace {

// The images of one camera and what its fill callback needs.
struct ServedCamera {
  FakeCameraInfo info;
  std::vector<std::vector<uint8_t>> images;  // image_bytes() each
  int bytes_per_pixel = 1;
  int64_t kill_after_frames = 0;
  std::atomic<int64_t> served{0};
  ArvGvFakeCamera* gv_camera = nullptr;
};

// Called by Aravis's camera thread for every frame it sends (free-run tick or
// acknowledged software trigger). Copies the requested region of interest of
// the next image; the fake camera has already set the buffer's size and ROI.
void FillFromFile(ArvBuffer* buffer, void* data, guint32 /*exposure_time_us*/, guint32 /*gain*/,
                  ArvPixelFormat /*pixel_format*/) {
  auto* camera = static_cast<ServedCamera*>(data);
  const int64_t n = camera->served.load();
  if (camera->kill_after_frames > 0 && n >= camera->kill_after_frames) {
    // The test bed's "camera dies mid-capture", after sending exactly
    // kill_after_frames images: no cleanup, no goodbye.
    ::raise(SIGKILL);
  }
  const std::vector<uint8_t>& image = camera->images[n % camera->images.size()];
  // Aravis hands the buffer to this callback to be written; its reported
  // size is not set yet, but the fake camera has checked that the ROI fits.
  size_t unused_size = 0;
  auto* out = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &unused_size)));
  const int roi_x = arv_buffer_get_image_x(buffer), roi_y = arv_buffer_get_image_y(buffer);
  const int roi_width = arv_buffer_get_image_width(buffer);
  const int roi_height = arv_buffer_get_image_height(buffer);
  const size_t bpp = camera->bytes_per_pixel;
  const size_t row_bytes = static_cast<size_t>(roi_width) * bpp;
  std::memset(out, 0, row_bytes * roi_height);
  const int copy_width = std::clamp(camera->info.width - roi_x, 0, roi_width);
  for (int y = 0; y < roi_height && roi_y + y < camera->info.height; ++y) {
    std::memcpy(out + y * row_bytes,
                image.data() + (static_cast<size_t>(roi_y + y) * camera->info.width + roi_x) * bpp,
                copy_width * bpp);
  }
  camera->served.fetch_add(1);
}

std::string NextAddress(const std::string& first, int offset) {
  in_addr address{};
  if (inet_pton(AF_INET, first.c_str(), &address) != 1) return "";
  address.s_addr = htonl(ntohl(address.s_addr) + offset);
  char text[INET_ADDRSTRLEN];
  inet_ntop(AF_INET, &address, text, sizeof(text));
  return text;
}

void SetRegister(ArvFakeCamera* camera, guint32 address, guint32 value) {
  arv_fake_camera_write_register(camera, address, value);
}

}  // namespace

void FakeCamerasOptions::Validate() const {
  constexpr const char* kName = "FakeCamerasOptions";
  Require(!frames_path.empty(), kName, "frames_path", "is empty: give the frames file");
  if (max_frames < 1) {
    ThrowOptionsError(kName, "max_frames",
                      "is " + std::to_string(max_frames) + "; it must be >= 1 (--max-frames)");
  }
  Require(trigger_poll_hz > 0.0, kName, "trigger_poll_hz", "must be > 0 (--trigger-poll-hz)");
  Require(kill_after_frames >= 0, kName, "kill_after_frames", "must be >= 0 (--kill-after)");
}

struct FakeCameras::Impl {
  std::vector<std::unique_ptr<ServedCamera>> served;
  std::vector<FakeCameraInfo> infos;

  ~Impl() {
    for (auto& camera : served) {
      if (camera->gv_camera != nullptr) g_object_unref(camera->gv_camera);
    }
  }
};

FakeCameras::FakeCameras(const FakeCamerasOptions& options) : impl_(std::make_unique<Impl>()) {
  options.Validate();
  FramesReader reader = FramesReader::Open(options.frames_path);
  std::vector<int> indices;
  if (options.cameras.empty()) {
    for (int c = 0; c < reader.num_cameras(); ++c) indices.push_back(c);
  } else {
    for (const std::string& id : options.cameras) {
      const int c = reader.CameraIndex(id);
      if (c < 0) {
        std::string known;
        for (const FrameCameraInfo& camera : reader.cameras()) known += " " + camera.id;
        throw InputError(options.frames_path, "/camera_ids", "has no camera '" + id + "'",
                         "serve one of its cameras:" + known);
      }
      indices.push_back(c);
    }
  }
  if (!options.addresses.empty() && options.addresses.size() != indices.size()) {
    throw UsageError(std::to_string(options.addresses.size()) + " addresses for " +
                     std::to_string(indices.size()) + " cameras: give one address per camera");
  }
  const int64_t frames = std::min<int64_t>(reader.num_frames(), options.max_frames);
  if (frames < 1) {
    throw InputError(options.frames_path, "", "holds no frames", "serve a file with images");
  }
  for (size_t i = 0; i < indices.size(); ++i) {
    const FrameCameraInfo& source = reader.cameras()[indices[i]];
    const std::string serial = options.serial_prefix + source.id;
    if (serial.size() >= 16) {
      throw InputError(options.frames_path, "/camera_ids",
                       "serial '" + serial + "' is longer than a GigE Vision serial (15)",
                       "use a shorter --serial-prefix or shorter camera ids");
    }
    auto camera = std::make_unique<ServedCamera>();
    camera->info.id = source.id;
    camera->info.serial = serial;
    camera->info.address = options.addresses.empty()
                               ? NextAddress(options.first_address, static_cast<int>(i))
                               : options.addresses[i];
    if (camera->info.address.empty()) {
      throw UsageError("'" + options.first_address + "' is not an IPv4 address");
    }
    camera->info.device_id = "Aravis-Fake-" + serial;
    camera->info.width = source.width;
    camera->info.height = source.height;
    camera->info.bit_depth = source.bit_depth;
    camera->bytes_per_pixel = source.bytes_per_pixel();
    camera->kill_after_frames = options.kill_after_frames;
    camera->images.resize(frames);
    for (int64_t t = 0; t < frames; ++t) {
      camera->images[t].resize(source.image_bytes());
      // A missing or damaged image is served dark, as a camera would send it.
      reader.ReadImage(t, indices[i], camera->images[t].data());
    }
    impl_->served.push_back(std::move(camera));
  }
  for (auto& camera : impl_->served) {
    camera->gv_camera =
        arv_gv_fake_camera_new(camera->info.address.c_str(), camera->info.serial.c_str());
    if (camera->gv_camera == nullptr || !arv_gv_fake_camera_is_running(camera->gv_camera)) {
      throw InputError(camera->info.address, "",
                       "cannot start a fake GigE Vision camera on this address",
                       "give the host the address first (as root: ip addr add " +
                           camera->info.address + "/32 dev lo), or choose one it owns");
    }
    ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(camera->gv_camera);
    SetRegister(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH, camera->info.width);
    SetRegister(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT, camera->info.height);
    SetRegister(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, camera->info.width);
    SetRegister(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, camera->info.height);
    SetRegister(fake, ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT,
                camera->bytes_per_pixel == 1 ? ARV_PIXEL_FORMAT_MONO_8 : ARV_PIXEL_FORMAT_MONO_16);
    arv_fake_camera_set_trigger_frequency(fake, options.trigger_poll_hz);
    arv_fake_camera_set_fill_pattern(fake, FillFromFile, camera.get());
    impl_->infos.push_back(camera->info);
    MC_LOG(kDebug) << "fake camera " << camera->info.device_id << " on " << camera->info.address
                   << ": " << camera->info.width << "x" << camera->info.height << ", " << frames
                   << " images";
  }
}

FakeCameras::~FakeCameras() = default;

const std::vector<FakeCameraInfo>& FakeCameras::cameras() const { return impl_->infos; }

int64_t FakeCameras::served(int index) const { return impl_->served[index]->served.load(); }

}  // namespace mc
