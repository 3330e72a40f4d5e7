#include "tools/mc-centroid/source.h"

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/util/error.h"
#include "formats/calibration/calibration_file.h"
#include "tools/mc-centroid/image_file.h"

namespace mc {
namespace {

class FramesFileSource : public FrameSource {
 public:
  // Without the time stamps (unused here), and the provenance from the same
  // open file: the open runs on one thread before any image is read.
  explicit FramesFileSource(const std::string& path)
      : path_(path),
        reader_(FramesReader::Open(path, {.timestamps = false})),
        provenance_(reader_.provenance()) {}

  int64_t num_frames() const override { return reader_.num_frames(); }
  const std::vector<FrameCameraInfo>& cameras() const override { return reader_.cameras(); }
  const TrialInfo& trial() const override { return reader_.trial(); }
  FrameStatus status(int64_t frame, int camera) const override {
    return reader_.status(frame, camera);
  }
  ImageReadStatus ReadImage(int64_t frame, int camera, void* pixels,
                            std::string* problem) const override {
    return reader_.ReadImage(frame, camera, pixels, problem);
  }
  ImageReadStatus ReadImage(int64_t frame, int camera, ImageBuffer* image,
                            std::string* problem) const override {
    return reader_.ReadImage(frame, camera, image, problem);
  }
  bool parallel_reads() const override { return reader_.parallel_decode(); }
  std::vector<std::string> inputs() const override { return {path_}; }
  std::optional<Provenance> provenance() const override { return provenance_; }

 private:
  std::string path_;
  FramesReader reader_;
  Provenance provenance_;
};

bool IsImageFile(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".pgm" || ext == ".png" || ext == ".tif" || ext == ".tiff";
}

// "img2.png" < "img10.png": runs of digits compare by value.
bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      size_t is = i, js = j;  // skip leading zeros
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int order = a.compare(is, ie - is, b, js, je - js);
      if (order != 0) return order < 0;
      if (ie - i != je - j) return ie - i < je - j;  // fewer leading zeros first
      i = ie;
      j = je;
      continue;
    }
    if (a[i] != b[j]) return a[i] < b[j];
    ++i;
    ++j;
  }
  return a.size() - i < b.size() - j;
}

std::string SizeText(int width, int height) {
  return std::to_string(width) + " x " + std::to_string(height);
}

// Reads one image and checks it is a one-channel 8- or 16-bit image.
ImageFile ReadGrayImage(const std::string& path) {
  ImageFile image = ReadImageFile(path);
  if (image.channels != 1) {
    throw InputError(
        path, "",
        "has " + std::to_string(image.channels) +
            " channels, but marker images are one-channel (grayscale)",
        "save the images as grayscale (e.g. 'convert in.png -colorspace Gray out.png')");
  }
  if (image.sample_bytes == 0) {
    throw InputError(
        path, "",
        "has " + image.depth_name + " pixels, but 8-bit or 16-bit unsigned pixels are needed",
        "convert the images to 8- or 16-bit unsigned integers");
  }
  return image;
}

class ImageSequenceSource : public FrameSource {
 public:
  explicit ImageSequenceSource(const ImageSequenceOptions& options) {
    if (options.cameras.empty()) throw UsageError("no image sequence given (--images ID=PATH)");
    if (!(options.frame_rate_hz > 0)) {
      throw UsageError("image sequences need their frame rate: --rate-hz HZ (> 0)");
    }
    size_t frames = 0;
    for (const ImageSequenceSpec& spec : options.cameras) {
      std::vector<std::string> files = ListImageSequence(spec);
      if (files_.empty()) {
        frames = files.size();
      } else if (files.size() != frames) {
        throw InputError(spec.pattern, "",
                         "camera " + spec.camera_id + " has " + std::to_string(files.size()) +
                             " images, but camera " + options.cameras.front().camera_id + " has " +
                             std::to_string(frames),
                         "give every camera the same frames (one image per frame)");
      }
      const ImageFile first = ReadGrayImage(files.front());
      FrameCameraInfo info;
      info.id = spec.camera_id;
      info.width = first.width;
      info.height = first.height;
      // 8-bit files hold 8 significant bits; 16-bit ones --bit-depth (16).
      const bool wide = first.sample_bytes == 2;
      info.bit_depth = wide ? (options.bit_depth > 0 ? options.bit_depth : 16) : 8;
      cameras_.push_back(info);
      files_.push_back(std::move(files));
      inputs_.push_back(spec.pattern);
    }
    trial_.frame_rate_hz = options.frame_rate_hz;
    trial_.frame_index.resize(frames);
    for (size_t t = 0; t < frames; ++t) trial_.frame_index[t] = static_cast<int64_t>(t);
    if (!options.calibration_path.empty()) {
      const Calibration calibration = ReadCalibrationFile(options.calibration_path);
      for (const FrameCameraInfo& camera : cameras_) {
        const int c = calibration.FindCamera(camera.id);
        if (c < 0) {
          throw InputError(options.calibration_path, "",
                           "has no camera '" + camera.id + "' (named by --images)",
                           "use the calibration's camera ids in --images ID=PATH");
        }
        const Camera& calibrated = calibration.cameras[c];
        if (calibrated.width != camera.width || calibrated.height != camera.height) {
          throw InputError(options.calibration_path, "camera " + camera.id,
                           "image_size is " + SizeText(calibrated.width, calibrated.height) +
                               ", but the images are " + SizeText(camera.width, camera.height),
                           "use the calibration of these cameras");
        }
      }
      std::ifstream in(options.calibration_path, std::ios::binary);
      std::stringstream text;
      text << in.rdbuf();
      trial_.calibration_yaml = text.str();
      inputs_.push_back(options.calibration_path);
    }
  }

  int64_t num_frames() const override { return static_cast<int64_t>(trial_.frame_index.size()); }
  const std::vector<FrameCameraInfo>& cameras() const override { return cameras_; }
  const TrialInfo& trial() const override { return trial_; }
  FrameStatus status(int64_t, int) const override { return FrameStatus::kOk; }
  ImageReadStatus ReadImage(int64_t frame, int camera, void* pixels, std::string*) const override {
    const std::string& path = files_[camera][frame];
    const ImageFile image = ReadGrayImage(path);
    const FrameCameraInfo& info = cameras_[camera];
    const int bytes = image.sample_bytes;
    if (image.width != info.width || image.height != info.height ||
        bytes != info.bytes_per_pixel()) {
      throw InputError(path, "",
                       "is a " + SizeText(image.width, image.height) + " " +
                           std::to_string(8 * bytes) + "-bit image, but camera " + info.id +
                           "'s first image is " + SizeText(info.width, info.height) + " " +
                           std::to_string(8 * info.bytes_per_pixel()) + "-bit",
                       "give every image of a camera the same size and pixel type");
    }
    std::memcpy(pixels, image.pixels.data(), image.pixels.size());
    return ImageReadStatus::kOk;
  }
  bool parallel_reads() const override { return true; }
  std::vector<std::string> inputs() const override { return inputs_; }
  std::optional<Provenance> provenance() const override { return std::nullopt; }

 private:
  std::vector<FrameCameraInfo> cameras_;
  std::vector<std::vector<std::string>> files_;
  std::vector<std::string> inputs_;
  TrialInfo trial_;
};

}  // namespace

std::unique_ptr<FrameSource> OpenFramesSource(const std::string& path) {
  auto source = std::make_unique<FramesFileSource>(path);
  if (source->num_frames() == 0) {
    throw InputError(path, "", "the trial holds no frames",
                     "record or synthesize a trial with at least one frame");
  }
  if (source->cameras().empty()) {
    throw InputError(path, "/camera_ids", "the trial has no cameras",
                     "record the trial with at least one camera");
  }
  return source;
}

std::vector<std::string> ListImageSequence(const ImageSequenceSpec& spec) {
  std::vector<std::string> files;
  std::error_code ec;
  if (std::filesystem::is_directory(spec.pattern, ec)) {
    for (const auto& entry : std::filesystem::directory_iterator(spec.pattern, ec)) {
      if (entry.is_regular_file(ec) && IsImageFile(entry.path())) {
        files.push_back(entry.path().string());
      }
    }
  } else {
    glob_t matches{};
    const int status = ::glob(spec.pattern.c_str(), 0, nullptr, &matches);
    if (status == 0) {
      for (size_t i = 0; i < matches.gl_pathc; ++i) {
        const std::string path = matches.gl_pathv[i];
        if (std::filesystem::is_regular_file(path, ec)) files.push_back(path);
      }
    }
    ::globfree(&matches);
  }
  if (files.empty()) {
    throw InputError(spec.pattern, "",
                     "matches no image (camera " + spec.camera_id +
                         "; a directory needs *.pgm, *.png, *.tif or *.tiff files)",
                     "check the directory or the glob (quote it so the shell does not expand it)");
  }
  std::sort(files.begin(), files.end(), NaturalLess);
  return files;
}

std::unique_ptr<FrameSource> OpenImageSequences(const ImageSequenceOptions& options) {
  return std::make_unique<ImageSequenceSource>(options);
}

}  // namespace mc
