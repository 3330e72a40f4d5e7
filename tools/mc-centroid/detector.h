#pragma once

// The blob detector of mc-centroid: threshold, 8-connected components in one
// pass over the image, sub-pixel centres (tools/mc-centroid/README.md).
//
// Pixel convention (formats/SPEC.md): the centre of the top-left pixel is
// (0, 0), x to the right, y down. A pixel belongs to the foreground when its
// value I exceeds the threshold T (I > T); its weight is w = I − T, so the
// centre is sum(w·x) / sum(w): pixels at the threshold weigh nothing, which
// removes the bias of cutting a blob's profile off at T.
//
// The scan skips dark pixels 64 bytes at a time with SSE2 (most of a marker
// image is black), turns bright stretches of a row into runs and joins runs
// of neighbouring rows with union-find, accumulating each blob's integer
// moments as it goes; nothing is written per pixel. Blobs that look merged
// (two intensity maxima) are split and blobs cut by the image border, a mask
// or an occluder are refit: their profile, or their edge's circle when
// saturated (tools/mc-centroid/refine.h).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "formats/stage/centroids_file.h"
#include "formats/stage/frames_file.h"
#include "tools/mc-centroid/mask.h"
#include "tools/mc-centroid/refine.h"

namespace mc {

// One grayscale image: uint8 (bit depth up to 8) or uint16 (up to 16).
struct ImageView {
  const void* pixels = nullptr;
  int width = 0, height = 0;
  int bytes_per_pixel = 1;  // 1 or 2
  int bit_depth = 8;        // significant bits; saturation at 2^bit_depth − 1
  ptrdiff_t stride = 0;     // pixels from one row to the next; 0 means width

  int max_value() const { return (1 << bit_depth) - 1; }
  ptrdiff_t row_stride() const { return stride > 0 ? stride : width; }
};

// The level a camera's images are cut at, and what is known of the sensor
// below it (for the significance tests of splitting).
struct ThresholdLevel {
  int threshold = 0;      // foreground: I > threshold (DN)
  double background = 0;  // background level (DN)
  double noise_sd = 0;    // background noise SD (DN); 0 when unknown
};

struct DetectorOptions {
  int min_area = 2;            // px: smaller blobs (hot pixels, noise) are dropped
  int max_area = 10000;        // px: larger ones (lamps, reflections) are dropped
  double min_roundness = 0.0;  // blobs whose roundness is below are dropped
  // Blobs whose roundness is below this are examined: split when their
  // intensity shows two or more maxima, else circle-fitted when their edge
  // shows a cut (an occluder).
  double refine_roundness = 0.8;
  bool split_merged = true;  // split merged markers
  bool fit_partial = true;   // refit blobs cut by the border, a mask or an occluder

  // Throws OptionsError naming the field and the rule it breaks.
  void Validate() const;
};

// Counts of one or more Detect calls.
struct DetectStats {
  int64_t components = 0;   // connected components found
  int64_t too_small = 0;    // dropped by min_area
  int64_t too_large = 0;    // dropped by max_area
  int64_t not_round = 0;    // dropped by min_roundness
  int64_t split_blobs = 0;  // components split into several centroids
  int64_t split_parts = 0;  // centroids they gave
  int64_t fitted = 0;       // centres refit (cut blobs: profile or circle fit)
  int64_t centroids = 0;    // centroids reported

  void Add(const DetectStats& other);
};

// A row's stretch of foreground pixels [x0, x1), part of blob `blob` (an
// index that union-find may later merge).
struct ForegroundRun {
  int32_t y = 0, x0 = 0, x1 = 0;
  int32_t blob = 0;
};

// Finds the blobs of images; one per worker thread (it keeps its workspace,
// so Detect does not allocate once warm).
class BlobDetector {
 public:
  explicit BlobDetector(const DetectorOptions& options);

  // Appends the centroids of `image` to *out in raster order of each blob's
  // first pixel (split parts in order of their peaks). `mask`, when given,
  // has the image's size; masked pixels count as background. `nonzero`, when
  // given, are the spans of pixels outside which every pixel is zero (by row,
  // then column, apart: ImageBuffer::NonZeroSpans); only they are scanned.
  void Detect(const ImageView& image, const ThresholdLevel& level, const PixelMask* mask,
              std::vector<Centroid>* out, DetectStats* stats,
              const std::vector<ImageSpan>* nonzero = nullptr);

  // Only the connected components' runs, without centroids (mask learning).
  void FindRuns(const ImageView& image, int threshold, const PixelMask* mask,
                const std::vector<ImageSpan>* nonzero = nullptr);

  // The foreground runs of the last image, in raster order.
  std::span<const ForegroundRun> runs() const { return runs_; }

  const DetectorOptions& options() const { return options_; }

 private:
  struct Blob {
    int64_t s0, sx, sy;    // sum of w, w·x, w·y
    double sxx, sxy, syy;  // second moments
    double q0, qx, qy;     // sum of w², w²·x, w²·y (a second centre, for asymmetry)
    int32_t area, peak;
    int32_t x_min, x_max, y_min, y_max;
    int32_t parent;
    uint8_t border;     // touches the image border
    uint8_t mask_edge;  // touches a masked pixel
  };

  template <typename Pixel>
  void Scan(const ImageView& image, int threshold, const PixelMask* mask,
            const std::vector<ImageSpan>* nonzero);
  void AddRun(int y, int x0, int x1, int64_t s0, int64_t s1, double s2, double q0, double q1,
              int peak, bool border, bool mask_edge);
  int32_t Find(int32_t blob);
  int32_t Union(int32_t a, int32_t b);
  void BeginRow(int y);
  void Finish(const ImageView& image, const ThresholdLevel& level, const PixelMask* mask,
              std::vector<Centroid>* out, DetectStats* stats);
  template <typename Pixel>
  void FillPatch(const ImageView& image, const PixelMask* mask, int root, int threshold);

  DetectorOptions options_;
  std::vector<ForegroundRun> runs_;
  std::vector<PixelSpan> row_spans_;  // scratch of Scan: one row's spans
  std::vector<Blob> blobs_;
  // Rows: the previous row's runs are runs_[prev_begin_, prev_end_).
  int32_t prev_begin_ = 0, prev_end_ = 0, cursor_ = 0, row_begin_ = 0, last_row_ = -2;
  int width_ = 0, height_ = 0;
  // Refinement.
  std::vector<int32_t> run_order_;   // runs sorted by their final blob
  std::vector<int32_t> blob_first_;  // per blob: start in run_order_
  std::vector<int32_t> group_fill_;
  BlobPatch patch_;
  BlobRefiner refiner_;
};

}  // namespace mc
