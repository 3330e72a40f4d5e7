#include "tools/mc-centroid/mask.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "core/util/atomic_file.h"
#include "core/util/error.h"
#include "tools/mc-centroid/image_file.h"

namespace mc {

PixelMask::PixelMask(int width, int height) : width_(width), height_(height) {
  MC_CHECK(width > 0 && height > 0) << width << " x " << height;
  Rebuild();
}

void PixelMask::MakeBitmap() {
  // Made on the first Add: an unmasked camera costs no 1 MB bitmap to zero
  // and scan (~5 % of mc-centroid on a 10 s, 10-camera trial).
  if (bitmap_.empty()) bitmap_.assign(static_cast<size_t>(width_) * height_, 0);
}

void PixelMask::AddRectangle(const MaskRect& rect) {
  const int x0 = std::max(0, rect.x), y0 = std::max(0, rect.y);
  const int x1 = static_cast<int>(std::min<int64_t>(width_, int64_t{rect.x} + rect.width));
  const int y1 = static_cast<int>(std::min<int64_t>(height_, int64_t{rect.y} + rect.height));
  MakeBitmap();
  for (int y = y0; y < y1; ++y) {
    uint8_t* row = bitmap_.data() + static_cast<size_t>(y) * width_;
    for (int x = x0; x < x1; ++x) row[x] = 1;
  }
  Rebuild();
}

void PixelMask::AddBitmap(std::span<const uint8_t> bitmap) {
  const size_t size = static_cast<size_t>(width_) * height_;
  MC_CHECK(bitmap.size() == size) << bitmap.size() << " vs " << size;
  MakeBitmap();
  for (size_t i = 0; i < bitmap.size(); ++i) {
    if (bitmap[i] != 0) bitmap_[i] = 1;
  }
  Rebuild();
}

void PixelMask::Add(const PixelMask& other) {
  MC_CHECK(other.width_ == width_ && other.height_ == height_)
      << other.width_ << " x " << other.height_ << " vs " << width_ << " x " << height_;
  if (!other.bitmap_.empty()) AddBitmap(other.bitmap_);
}

void PixelMask::Dilate(int margin) {
  if (margin <= 0 || empty()) return;
  // Separable: a running window along x, then along y.
  std::vector<uint8_t> grown(bitmap_.size(), 0);
  for (int y = 0; y < height_; ++y) {
    const uint8_t* in = bitmap_.data() + static_cast<size_t>(y) * width_;
    uint8_t* out = grown.data() + static_cast<size_t>(y) * width_;
    int last = std::numeric_limits<int>::min() / 2;  // last masked x seen
    for (int x = 0; x < width_ + margin; ++x) {
      if (x < width_ && in[x]) last = x;
      const int target = x - margin;  // covered when a masked pixel lies in [target-m, target+m]
      if (target >= 0 && x - last <= 2 * margin) out[target] = 1;
    }
  }
  std::fill(bitmap_.begin(), bitmap_.end(), 0);
  for (int x = 0; x < width_; ++x) {
    int last = std::numeric_limits<int>::min() / 2;
    for (int y = 0; y < height_ + margin; ++y) {
      if (y < height_ && grown[static_cast<size_t>(y) * width_ + x]) last = y;
      const int target = y - margin;
      if (target >= 0 && y - last <= 2 * margin)
        bitmap_[static_cast<size_t>(target) * width_ + x] = 1;
    }
  }
  Rebuild();
}

void PixelMask::Rebuild() {
  open_.clear();
  row_begin_.assign(height_ + 1, 0);
  masked_pixels_ = 0;
  if (bitmap_.empty()) {  // nothing masked: one open span per row
    for (int y = 0; y <= height_; ++y) row_begin_[y] = y;
    open_.assign(height_, PixelSpan{0, width_});
    return;
  }
  for (int y = 0; y < height_; ++y) {
    row_begin_[y] = static_cast<int32_t>(open_.size());
    const uint8_t* row = bitmap_.data() + static_cast<size_t>(y) * width_;
    int x = 0;
    while (x < width_) {
      while (x < width_ && row[x]) {
        ++masked_pixels_;
        ++x;
      }
      if (x >= width_) break;
      const int x0 = x;
      while (x < width_ && !row[x]) ++x;
      open_.push_back({x0, x});
    }
  }
  row_begin_[height_] = static_cast<int32_t>(open_.size());
}

std::vector<MaskRect> PixelMask::ToRectangles() const {
  std::vector<MaskRect> done;
  std::vector<MaskRect> open;  // rectangles that may grow into the current row
  std::vector<MaskRect> next;
  if (bitmap_.empty()) return done;
  for (int y = 0; y <= height_; ++y) {
    next.clear();
    if (y < height_) {
      const uint8_t* row = bitmap_.data() + static_cast<size_t>(y) * width_;
      for (int x = 0; x < width_;) {
        if (!row[x]) {
          ++x;
          continue;
        }
        const int x0 = x;
        while (x < width_ && row[x]) ++x;
        auto same = std::find_if(open.begin(), open.end(), [&](const MaskRect& r) {
          return r.x == x0 && r.width == x - x0 && r.y + r.height == y;
        });
        if (same != open.end()) {
          MaskRect grown = *same;
          ++grown.height;
          open.erase(same);
          next.push_back(grown);
        } else {
          next.push_back({x0, y, x - x0, 1});
        }
      }
    }
    for (const MaskRect& r : open) done.push_back(r);  // did not continue
    open.swap(next);
  }
  std::sort(done.begin(), done.end(), [](const MaskRect& a, const MaskRect& b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  return done;
}

// ---------------------------------------------------------------------------
// Mask files

namespace {

constexpr const char* kMaskFormat = "mc.masks";

std::string Line(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? "line " + std::to_string(mark.line + 1) : "";
}

[[noreturn]] void Fail(const std::string& path, const YAML::Node& node, const std::string& problem,
                       const std::string& remedy) {
  throw InputError(path, Line(node), problem, remedy);
}

int ReadInt(const std::string& path, const YAML::Node& node, const std::string& what) {
  if (!node.IsScalar()) Fail(path, node, what + " must be an integer", "write a whole number");
  try {
    const std::string text = node.Scalar();
    size_t used = 0;
    const long long value = std::stoll(text, &used);
    if (used != text.size() || value < std::numeric_limits<int>::min() ||
        value > std::numeric_limits<int>::max()) {
      throw std::invalid_argument(text);
    }
    return static_cast<int>(value);
  } catch (const std::exception&) {
    Fail(path, node, what + " must be an integer, not '" + node.Scalar() + "'",
         "write a whole number");
  }
}

void CheckKeys(const std::string& path, const YAML::Node& map, const std::set<std::string>& valid,
               const std::string& where) {
  std::set<std::string> seen;
  for (const auto& entry : map) {
    const std::string key = entry.first.as<std::string>();
    if (!valid.count(key)) {
      std::string list;
      for (const std::string& k : valid) list += (list.empty() ? "" : ", ") + k;
      Fail(path, entry.first, "unknown key '" + key + "' in " + where, "valid keys: " + list);
    }
    if (!seen.insert(key).second) {
      Fail(path, entry.first, "key '" + key + "' given twice in " + where, "keep one of them");
    }
  }
}

}  // namespace

MaskFile ReadMaskFile(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path, "", "cannot be opened", "check the path and its permissions");
  } catch (const YAML::Exception& e) {
    throw InputError(path, e.mark.line >= 0 ? "line " + std::to_string(e.mark.line + 1) : "",
                     "is not valid YAML: " + e.msg, "fix the syntax");
  }
  if (!root.IsMap()) {
    throw InputError(path, "", "is not a YAML map",
                     "start it with 'format: mc.masks' (see tools/mc-centroid/README.md)");
  }
  CheckKeys(path, root, {"format", "format_version", "cameras"}, "the file");
  const YAML::Node format = root["format"];
  if (!format || !format.IsScalar() || format.Scalar() != kMaskFormat) {
    throw InputError(
        path, format ? Line(format) : "",
        format ? "format is '" + (format.IsScalar() ? format.Scalar() : "?") + "', not 'mc.masks'"
               : "has no 'format: mc.masks'",
        "a mask file starts with 'format: mc.masks' and 'format_version: 1'");
  }
  const YAML::Node version = root["format_version"];
  if (!version) {
    throw InputError(path, "", "has no format_version", "add 'format_version: 1'");
  }
  const std::string version_text = version.IsScalar() ? version.Scalar() : "";
  if (version_text != "1" && version_text.rfind("1.", 0) != 0) {
    Fail(path, version, "format_version '" + version_text + "' is not supported",
         "this build reads mc.masks version 1");
  }
  const YAML::Node cameras = root["cameras"];
  if (!cameras || !cameras.IsSequence()) {
    throw InputError(path, cameras ? Line(cameras) : "", "needs a list 'cameras'",
                     "give one entry per camera: '- id: cam01' with rectangles and/or images");
  }
  MaskFile file;
  file.path = path;
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  std::set<std::string> ids;
  for (const YAML::Node& entry : cameras) {
    if (!entry.IsMap()) Fail(path, entry, "a camera entry must be a map", "write '- id: cam01'");
    CheckKeys(path, entry, {"id", "image_size", "rectangles", "images"}, "a camera entry");
    CameraMaskSpec spec;
    spec.line = entry.Mark().line + 1;
    const YAML::Node id = entry["id"];
    if (!id || !id.IsScalar() || id.Scalar().empty()) {
      Fail(path, entry, "a camera entry has no id", "add 'id: <camera id>'");
    }
    spec.id = id.Scalar();
    if (!ids.insert(spec.id).second) {
      Fail(path, id, "camera '" + spec.id + "' is listed twice", "merge the two entries");
    }
    if (const YAML::Node size = entry["image_size"]) {
      if (!size.IsSequence() || size.size() != 2) {
        Fail(path, size, "image_size must be [width, height]", "write e.g. [1024, 1024]");
      }
      spec.width = ReadInt(path, size[0], "image_size width");
      spec.height = ReadInt(path, size[1], "image_size height");
      if (spec.width <= 0 || spec.height <= 0) {
        Fail(path, size, "image_size must be positive", "write e.g. [1024, 1024]");
      }
    }
    if (const YAML::Node rects = entry["rectangles"]) {
      if (!rects.IsSequence()) {
        Fail(path, rects, "rectangles must be a list of [x, y, width, height]",
             "write e.g. '- [100, 200, 16, 16]'");
      }
      for (const YAML::Node& r : rects) {
        if (!r.IsSequence() || r.size() != 4) {
          Fail(path, r, "a rectangle must be [x, y, width, height]",
               "write four integers (pixels), e.g. [100, 200, 16, 16]");
        }
        MaskRect rect{ReadInt(path, r[0], "x"), ReadInt(path, r[1], "y"),
                      ReadInt(path, r[2], "width"), ReadInt(path, r[3], "height")};
        if (rect.width <= 0 || rect.height <= 0) {
          Fail(path, r, "a rectangle's width and height must be positive", "fix the rectangle");
        }
        spec.rectangles.push_back(rect);
      }
    }
    if (const YAML::Node images = entry["images"]) {
      if (!images.IsSequence()) {
        Fail(path, images, "images must be a list of mask image paths",
             "write e.g. [cam01_mask.png]");
      }
      for (const YAML::Node& image : images) {
        if (!image.IsScalar() || image.Scalar().empty()) {
          Fail(path, image, "a mask image must be a path", "write e.g. cam01_mask.png");
        }
        std::filesystem::path p(image.Scalar());
        if (p.is_relative()) p = base / p;
        spec.images.push_back(p.string());
      }
    }
    file.cameras.push_back(std::move(spec));
  }
  return file;
}

PixelMask BuildMask(const MaskFile& file, const CameraMaskSpec& spec, int width, int height) {
  const std::string place = "line " + std::to_string(spec.line) + ", camera " + spec.id;
  if (spec.width != 0 && (spec.width != width || spec.height != height)) {
    throw InputError(file.path, place,
                     "image_size is " + std::to_string(spec.width) + " x " +
                         std::to_string(spec.height) + ", but the camera's images are " +
                         std::to_string(width) + " x " + std::to_string(height),
                     "make the mask for this camera's image size");
  }
  PixelMask mask(width, height);
  for (const MaskRect& rect : spec.rectangles) mask.AddRectangle(rect);
  for (const std::string& image_path : spec.images) {
    ImageFile image;
    try {
      image = ReadImageFile(image_path);
    } catch (const InputError&) {
      throw InputError(file.path, place, "mask image '" + image_path + "' cannot be read",
                       "check that it exists and is a PGM, PNG or TIFF image");
    }
    if (image.channels != 1) {
      throw InputError(
          file.path, place,
          "mask image '" + image_path + "' has " + std::to_string(image.channels) + " channels",
          "save it as a one-channel (grayscale) image; nonzero pixels are masked");
    }
    if (image.width != width || image.height != height) {
      throw InputError(file.path, place,
                       "mask image '" + image_path + "' is " + std::to_string(image.width) + " x " +
                           std::to_string(image.height) + ", but the camera's images are " +
                           std::to_string(width) + " x " + std::to_string(height),
                       "make the mask image the camera's size");
    }
    if (image.sample_bytes == 0) {
      throw InputError(file.path, place,
                       "mask image '" + image_path + "' has " + image.depth_name + " pixels",
                       "save it as an 8- or 16-bit image; nonzero pixels are masked");
    }
    // 255 where masked, as cv::Mat's `image != 0` gave.
    std::vector<uint8_t> bitmap(static_cast<size_t>(width) * height);
    for (size_t i = 0; i < bitmap.size(); ++i) {
      const uint8_t* sample = image.pixels.data() + i * image.sample_bytes;
      bitmap[i] = (sample[0] | (image.sample_bytes == 2 ? sample[1] : 0)) != 0 ? 255 : 0;
    }
    mask.AddBitmap(bitmap);
  }
  return mask;
}

void WriteMaskFile(const std::string& path, const std::vector<std::string>& camera_ids,
                   const std::vector<PixelMask>& masks) {
  MC_CHECK(camera_ids.size() == masks.size()) << camera_ids.size() << " vs " << masks.size();
  std::ostringstream out;
  out << "# Written by mc-centroid: masked pixels per camera, as rectangles\n"
         "# [x, y, width, height] (pixels, top-left origin).\n"
      << "format: " << kMaskFormat << "\nformat_version: 1\ncameras:\n";
  for (size_t c = 0; c < masks.size(); ++c) {
    out << "  - id: \"" << camera_ids[c] << "\"\n";
    out << "    image_size: [" << masks[c].width() << ", " << masks[c].height() << "]\n";
    const std::vector<MaskRect> rects = masks[c].ToRectangles();
    out << "    rectangles:" << (rects.empty() ? " []" : "") << "\n";
    for (const MaskRect& r : rects) {
      out << "      - [" << r.x << ", " << r.y << ", " << r.width << ", " << r.height << "]\n";
    }
  }
  AtomicOutputFile file(path);
  {
    std::ofstream stream(file.temp_path(), std::ios::binary);
    stream << out.str();
    stream.flush();
    if (!stream) {
      throw InputError(path, "", "cannot be written", "check the directory and free space");
    }
  }
  file.Commit();
}

// ---------------------------------------------------------------------------
// Learning

MaskLearner::MaskLearner(int width, int height)
    : width_(width), height_(height), count_(static_cast<size_t>(width) * height, 0) {}

void MaskLearner::AddForeground(int y, int x0, int x1) {
  uint16_t* row = count_.data() + static_cast<size_t>(y) * width_;
  for (int x = x0; x < x1; ++x) {
    if (row[x] < std::numeric_limits<uint16_t>::max()) ++row[x];
  }
}

PixelMask MaskLearner::Learn(int min_frames, int margin) const {
  const int needed = std::max(1, min_frames);
  std::vector<uint8_t> bitmap(count_.size());
  for (size_t i = 0; i < count_.size(); ++i) bitmap[i] = count_[i] >= needed ? 1 : 0;
  PixelMask mask(width_, height_);
  mask.AddBitmap(bitmap);
  mask.Dilate(margin);
  return mask;
}

}  // namespace mc
