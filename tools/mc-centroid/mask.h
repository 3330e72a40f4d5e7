#pragma once

// Per-camera masks: pixels the blob detector treats as background (static
// reflections, other cameras' strobes). A mask comes from rectangles or mask
// images in a YAML file (ReadMaskFile), or is learned from an "empty volume"
// recording (MaskLearner), like the auto-mask of commercial systems.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace mc {

struct MaskRect {
  int x = 0, y = 0;           // top-left pixel
  int width = 0, height = 0;  // px
  bool operator==(const MaskRect&) const = default;
};

// An unmasked stretch of one row: pixels [x0, x1).
struct PixelSpan {
  int32_t x0 = 0, x1 = 0;
};

// Which pixels of one camera's images are masked. Kept as a bitmap (for
// neighbour tests) and, per row, the sorted unmasked spans (what the detector
// scans).
class PixelMask {
 public:
  PixelMask() = default;
  PixelMask(int width, int height);  // nothing masked

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return masked_pixels_ == 0; }  // nothing masked
  int64_t masked_pixels() const { return masked_pixels_; }
  bool masked(int x, int y) const {
    return !bitmap_.empty() && bitmap_[static_cast<size_t>(y) * width_ + x] != 0;
  }

  // Masks a rectangle (the part inside the image).
  void AddRectangle(const MaskRect& rect);
  // Masks the pixels where `bitmap` (width × height, row-major) is nonzero.
  void AddBitmap(std::span<const uint8_t> bitmap);
  // Masks everything `other` (same size) masks.
  void Add(const PixelMask& other);
  // Grows every masked region by `margin` pixels in x and y (a square).
  void Dilate(int margin);

  // The unmasked spans of row y, left to right.
  std::span<const PixelSpan> OpenSpans(int y) const {
    return std::span<const PixelSpan>(open_).subspan(row_begin_[y],
                                                     row_begin_[y + 1] - row_begin_[y]);
  }
  // Rectangles covering exactly the masked pixels (row runs, merged down
  // while the next row has the same run): compact for rectangular masks.
  std::vector<MaskRect> ToRectangles() const;

 private:
  void Rebuild();
  void MakeBitmap();

  int width_ = 0, height_ = 0;
  std::vector<uint8_t> bitmap_;  // empty while nothing was added
  std::vector<PixelSpan> open_;
  std::vector<int32_t> row_begin_;  // height + 1 offsets into open_
  int64_t masked_pixels_ = 0;
};

// One camera's entry of a mask file.
struct CameraMaskSpec {
  std::string id;
  int width = 0, height = 0;  // 0 when the file does not say
  std::vector<MaskRect> rectangles;
  std::vector<std::string> images;  // paths, resolved against the file's directory
  int line = 0;                     // where the entry starts (1-based), for messages
};

struct MaskFile {
  std::string path;
  std::vector<CameraMaskSpec> cameras;
};

// Reads a mask file (format: mc.masks, see tools/mc-centroid/README.md).
// Throws InputError with the file and line for every rule it breaks.
MaskFile ReadMaskFile(const std::string& path);

// The mask of one camera from its spec: rectangles plus mask images (read
// with OpenCV; one channel, the camera's size; nonzero pixels are masked).
// Throws InputError naming the mask file, the camera and the image.
PixelMask BuildMask(const MaskFile& file, const CameraMaskSpec& spec, int width, int height);

// Writes masks as an mc.masks file of rectangles, atomically.
void WriteMaskFile(const std::string& path, const std::vector<std::string>& camera_ids,
                   const std::vector<PixelMask>& masks);

// Learns one camera's mask from the foreground of empty-volume images: a
// pixel is masked when it was foreground (above the threshold) in at least
// `min_frames` of the images seen, and the result is grown by `margin`.
class MaskLearner {
 public:
  MaskLearner(int width, int height);
  // Adds the foreground pixels [x0, x1) of row y of one image. Call
  // EndImage() after each image.
  void AddForeground(int y, int x0, int x1);
  void EndImage() { ++images_; }
  int images() const { return images_; }
  PixelMask Learn(int min_frames, int margin) const;

 private:
  int width_, height_;
  std::vector<uint16_t> count_;  // saturating per-pixel counts
  int images_ = 0;
};

}  // namespace mc
