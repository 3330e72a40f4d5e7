#include "tools/mc-centroid/detector.h"

#include <algorithm>
#include <cmath>

#include "core/util/error.h"
#include "core/util/options_check.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace mc {
namespace {

// The first x in [x, end) with row[x] > t, or end. Dark pixels are skipped 64
// (8-bit) or 32 (16-bit) at a time.
inline int FindBright(const uint8_t* row, int x, int end, uint8_t t) {
#if defined(__SSE2__)
  const __m128i vt = _mm_set1_epi8(static_cast<char>(t));
  const __m128i zero = _mm_setzero_si128();
  while (x + 64 <= end) {
    const __m128i* p = reinterpret_cast<const __m128i*>(row + x);
    const __m128i m = _mm_max_epu8(_mm_max_epu8(_mm_loadu_si128(p), _mm_loadu_si128(p + 1)),
                                   _mm_max_epu8(_mm_loadu_si128(p + 2), _mm_loadu_si128(p + 3)));
    if (_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_subs_epu8(m, vt), zero)) != 0xFFFF) break;
    x += 64;
  }
  while (x + 16 <= end) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x));
    const int bright = _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_subs_epu8(v, vt), zero)) ^ 0xFFFF;
    if (bright != 0) return x + __builtin_ctz(static_cast<unsigned>(bright));
    x += 16;
  }
#endif
  for (; x < end; ++x) {
    if (row[x] > t) return x;
  }
  return end;
}

inline int FindBright(const uint16_t* row, int x, int end, uint16_t t) {
#if defined(__SSE2__)
  const __m128i vt = _mm_set1_epi16(static_cast<short>(t));
  const __m128i zero = _mm_setzero_si128();
  while (x + 32 <= end) {
    const __m128i* p = reinterpret_cast<const __m128i*>(row + x);
    const __m128i m = _mm_or_si128(_mm_or_si128(_mm_subs_epu16(_mm_loadu_si128(p), vt),
                                                _mm_subs_epu16(_mm_loadu_si128(p + 1), vt)),
                                   _mm_or_si128(_mm_subs_epu16(_mm_loadu_si128(p + 2), vt),
                                                _mm_subs_epu16(_mm_loadu_si128(p + 3), vt)));
    if (_mm_movemask_epi8(_mm_cmpeq_epi16(m, zero)) != 0xFFFF) break;
    x += 32;
  }
  while (x + 8 <= end) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x));
    const int bright = _mm_movemask_epi8(_mm_cmpeq_epi16(_mm_subs_epu16(v, vt), zero)) ^ 0xFFFF;
    if (bright != 0) return x + __builtin_ctz(static_cast<unsigned>(bright)) / 2;
    x += 8;
  }
#endif
  for (; x < end; ++x) {
    if (row[x] > t) return x;
  }
  return end;
}

}  // namespace

void DetectorOptions::Validate() const {
  constexpr const char* kName = "DetectorOptions";
  if (min_area < 1) {
    ThrowOptionsError(kName, "min_area",
                      "must be >= 1 px (--min-area-px), not " + std::to_string(min_area));
  }
  if (max_area < min_area) {
    ThrowOptionsError(kName, "max_area",
                      "(" + std::to_string(max_area) + ") must be >= min_area (" +
                          std::to_string(min_area) + ") (--max-area-px)");
  }
  Require(min_roundness >= 0 && min_roundness <= 1, kName, "min_roundness",
          "must be in [0, 1] (--min-roundness)");
  Require(refine_roundness >= 0 && refine_roundness <= 1, kName, "refine_roundness",
          "must be in [0, 1] (--refine-roundness)");
}

void DetectStats::Add(const DetectStats& o) {
  components += o.components;
  too_small += o.too_small;
  too_large += o.too_large;
  not_round += o.not_round;
  split_blobs += o.split_blobs;
  split_parts += o.split_parts;
  fitted += o.fitted;
  centroids += o.centroids;
}

BlobDetector::BlobDetector(const DetectorOptions& options) : options_(options) {
  options.Validate();
}

int32_t BlobDetector::Find(int32_t blob) {
  while (blobs_[blob].parent != blob) {
    blobs_[blob].parent = blobs_[blobs_[blob].parent].parent;
    blob = blobs_[blob].parent;
  }
  return blob;
}

// The older blob (smaller index) stays the root, so blobs keep the raster
// order of their first pixel.
int32_t BlobDetector::Union(int32_t a, int32_t b) {
  if (a > b) std::swap(a, b);
  Blob& root = blobs_[a];
  Blob& other = blobs_[b];
  other.parent = a;
  root.s0 += other.s0;
  root.sx += other.sx;
  root.sy += other.sy;
  root.sxx += other.sxx;
  root.sxy += other.sxy;
  root.syy += other.syy;
  root.q0 += other.q0;
  root.qx += other.qx;
  root.qy += other.qy;
  root.area += other.area;
  root.peak = std::max(root.peak, other.peak);
  root.x_min = std::min(root.x_min, other.x_min);
  root.x_max = std::max(root.x_max, other.x_max);
  root.y_min = std::min(root.y_min, other.y_min);
  root.y_max = std::max(root.y_max, other.y_max);
  root.border |= other.border;
  root.mask_edge |= other.mask_edge;
  return a;
}

void BlobDetector::BeginRow(int y) {
  if (last_row_ == y - 1) {
    prev_begin_ = row_begin_;
    prev_end_ = static_cast<int32_t>(runs_.size());
  } else {
    prev_begin_ = prev_end_ = static_cast<int32_t>(runs_.size());
  }
  cursor_ = prev_begin_;
  row_begin_ = static_cast<int32_t>(runs_.size());
}

void BlobDetector::AddRun(int y, int x0, int x1, int64_t s0, int64_t s1, double s2, double q0,
                          double q1, int peak, bool border, bool mask_edge) {
  // 8-connected: a run of the previous row [px0, px1) touches [x0, x1) when
  // px1 >= x0 and px0 <= x1.
  while (cursor_ < prev_end_ && runs_[cursor_].x1 < x0) ++cursor_;
  int32_t label = -1;
  for (int32_t q = cursor_; q < prev_end_ && runs_[q].x0 <= x1; ++q) {
    const int32_t r = Find(runs_[q].blob);
    label = label < 0 ? r : (r == label ? label : Union(label, r));
  }
  if (label < 0) {
    label = static_cast<int32_t>(blobs_.size());
    blobs_.push_back(Blob{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, x0, x1 - 1, y, y, label, 0, 0});
  }
  Blob& b = blobs_[label];
  const double yd = y;
  b.s0 += s0;
  b.sx += s1;
  b.sy += s0 * y;
  b.sxx += s2;
  b.sxy += yd * static_cast<double>(s1);
  b.syy += yd * yd * static_cast<double>(s0);
  b.q0 += q0;
  b.qx += q1;
  b.qy += yd * q0;
  b.area += x1 - x0;
  b.peak = std::max(b.peak, peak);
  b.x_min = std::min(b.x_min, x0);
  b.x_max = std::max(b.x_max, x1 - 1);
  b.y_max = y;
  b.border |= border;
  b.mask_edge |= mask_edge;
  runs_.push_back({y, x0, x1, label});
  last_row_ = y;
}

template <typename Pixel>
void BlobDetector::Scan(const ImageView& image, int threshold, const PixelMask* mask,
                        const std::vector<ImageSpan>* nonzero) {
  runs_.clear();
  blobs_.clear();
  last_row_ = -2;
  row_begin_ = prev_begin_ = prev_end_ = cursor_ = 0;
  width_ = image.width;
  height_ = image.height;
  if (threshold >= image.max_value()) return;  // nothing can exceed it
  const Pixel t = static_cast<Pixel>(std::max(0, threshold));
  const bool masked = mask != nullptr && !mask->empty();
  const PixelSpan whole{0, image.width};
  const ptrdiff_t stride = image.row_stride();
  const int last_y = image.height - 1;
  // A row's runs within `spans` (ascending, apart).
  const auto scan_row = [&](int y, std::span<const PixelSpan> spans) {
    const Pixel* row = static_cast<const Pixel*>(image.pixels) + y * stride;
    bool row_started = false;
    for (const PixelSpan& span : spans) {
      int x = span.x0;
      while (true) {
        x = FindBright(row, x, span.x1, t);
        if (x >= span.x1) break;
        if (!row_started) {
          BeginRow(y);
          row_started = true;
        }
        const int x0 = x;
        int64_t s0 = 0, s1 = 0;
        double s2 = 0, q0 = 0, q1 = 0;
        int peak = 0;
        do {
          const int64_t w = static_cast<int64_t>(row[x]) - t;
          const double wx = static_cast<double>(w * x);
          s0 += w;
          s1 += w * x;
          s2 += wx * x;
          q0 += static_cast<double>(w * w);
          q1 += wx * static_cast<double>(w);
          peak = std::max<int>(peak, row[x]);
          ++x;
        } while (x < span.x1 && row[x] > t);
        const bool border = x0 == 0 || x == image.width || y == 0 || y == last_y;
        bool mask_edge = false;
        if (masked) {
          mask_edge = x0 == span.x0 && span.x0 > 0;
          mask_edge |= x == span.x1 && span.x1 < image.width;
          const int a = std::max(0, x0 - 1), b = std::min(image.width, x + 1);
          for (int ny = y - 1; ny <= y + 1 && !mask_edge; ny += 2) {
            if (ny < 0 || ny >= image.height) continue;
            for (int nx = a; nx < b; ++nx) {
              if (mask->masked(nx, ny)) {
                mask_edge = true;
                break;
              }
            }
          }
        }
        AddRun(y, x0, x, s0, s1, s2, q0, q1, peak, border, mask_edge);
      }
    }
  };
  if (nonzero == nullptr) {
    for (int y = 0; y < image.height; ++y) {
      scan_row(y, masked ? mask->OpenSpans(y) : std::span<const PixelSpan>(&whole, 1));
    }
    return;
  }
  // Only where a pixel may be non-zero: a zero pixel is never above t (>= 0).
  const std::vector<ImageSpan>& list = *nonzero;
  for (size_t i = 0; i < list.size();) {
    const int y = list[i].y;
    row_spans_.clear();
    for (; i < list.size() && list[i].y == y; ++i) {
      row_spans_.push_back({std::max(0, list[i].x0), std::min(image.width, list[i].x1)});
    }
    if (y < 0 || y >= image.height) continue;
    scan_row(y, masked ? mask->OpenSpans(y) : std::span<const PixelSpan>(row_spans_));
  }
}

void BlobDetector::FindRuns(const ImageView& image, int threshold, const PixelMask* mask,
                            const std::vector<ImageSpan>* nonzero) {
  MC_CHECK(image.bytes_per_pixel == 1 || image.bytes_per_pixel == 2) << image.bytes_per_pixel;
  MC_CHECK(mask == nullptr || (mask->width() == image.width && mask->height() == image.height))
      << "mask of another size";
  if (image.bytes_per_pixel == 1) {
    Scan<uint8_t>(image, threshold, mask, nonzero);
  } else {
    Scan<uint16_t>(image, threshold, mask, nonzero);
  }
}

void BlobDetector::Detect(const ImageView& image, const ThresholdLevel& level,
                          const PixelMask* mask, std::vector<Centroid>* out, DetectStats* stats,
                          const std::vector<ImageSpan>* nonzero) {
  FindRuns(image, level.threshold, mask, nonzero);
  Finish(image, level, mask, out, stats);
}

template <typename Pixel>
void BlobDetector::FillPatch(const ImageView& image, const PixelMask* mask, int root,
                             int threshold) {
  const Blob& b = blobs_[root];
  const int m = BlobPatch::kMargin;
  patch_.Reset(b.x_min - m, b.y_min - m, b.x_max - b.x_min + 1 + 2 * m,
               b.y_max - b.y_min + 1 + 2 * m);
  const ptrdiff_t stride = image.row_stride();
  const bool masked = mask != nullptr && !mask->empty();
  for (int py = 0; py < patch_.height; ++py) {
    const int y = patch_.y0 + py;
    if (y < 0 || y >= image.height) continue;
    const Pixel* row = static_cast<const Pixel*>(image.pixels) + y * stride;
    for (int px = 0; px < patch_.width; ++px) {
      const int x = patch_.x0 + px;
      if (x < 0 || x >= image.width || (masked && mask->masked(x, y))) continue;
      const int i = patch_.Index(px, py);
      patch_.value[i] = row[x];
      patch_.state[i] = row[x] > threshold ? BlobPatch::kOther : BlobPatch::kBackground;
    }
  }
  for (int32_t k = blob_first_[root]; k < blob_first_[root + 1]; ++k) {
    const ForegroundRun& run = runs_[run_order_[k]];
    for (int x = run.x0; x < run.x1; ++x) {
      patch_.state[patch_.Index(x - patch_.x0, run.y - patch_.y0)] = BlobPatch::kBlob;
    }
  }
}

void BlobDetector::Finish(const ImageView& image, const ThresholdLevel& level,
                          const PixelMask* mask, std::vector<Centroid>* out, DetectStats* stats) {
  const int saturation = image.max_value();
  bool runs_grouped = false;
  const int32_t count = static_cast<int32_t>(blobs_.size());
  for (int32_t i = 0; i < count; ++i) {
    const Blob& b = blobs_[i];
    if (b.parent != i) continue;
    ++stats->components;
    if (b.area < options_.min_area) {
      ++stats->too_small;
      continue;
    }
    if (b.area > options_.max_area) {
      ++stats->too_large;
      continue;
    }
    Centroid c;
    const double s0 = static_cast<double>(b.s0);
    const double mx = static_cast<double>(b.sx) / s0, my = static_cast<double>(b.sy) / s0;
    c.x = static_cast<float>(mx);
    c.y = static_cast<float>(my);
    c.area = static_cast<float>(b.area);
    c.peak = static_cast<float>(b.peak);
    c.sum_intensity = static_cast<float>(s0);
    c.radius = static_cast<float>(std::sqrt(b.area / M_PI));
    const double vxx = b.sxx / s0 - mx * mx, vyy = b.syy / s0 - my * my, vxy = b.sxy / s0 - mx * my;
    const double half = 0.5 * (vxx + vyy);
    const double disc = std::sqrt(std::max(0.0, 0.25 * (vxx - vyy) * (vxx - vyy) + vxy * vxy));
    const double l1 = half + disc, l2 = std::max(0.0, half - disc);
    c.roundness = static_cast<float>(l1 > 1e-12 ? std::sqrt(l2 / l1) : 1.0);
    if (b.peak >= saturation) c.flags |= kCentroidSaturated;
    const bool cut = b.border || b.mask_edge;
    if (cut) c.flags |= kCentroidClipped;

    // Irregular: elongated, or lopsided (the w²-weighted centre, which leans
    // on the peak, lies away from the w-weighted one: a cut or a merged
    // pair of unequal markers; symmetric blobs have both at one place).
    const double lean = std::hypot(b.qx / b.q0 - mx, b.qy / b.q0 - my);
    const bool irregular =
        c.roundness < options_.refine_roundness || lean > std::max(0.08, 0.02 * c.radius);
    const bool refine =
        (options_.fit_partial && (cut || irregular)) || (options_.split_merged && irregular);
    const size_t first = out->size();
    if (!refine) {
      out->push_back(c);
    } else {
      if (!runs_grouped) {
        // Runs grouped by their final blob (a counting sort), once per image.
        blob_first_.assign(count + 1, 0);
        for (ForegroundRun& run : runs_) {
          run.blob = Find(run.blob);
          ++blob_first_[run.blob + 1];
        }
        for (int32_t k = 0; k < count; ++k) blob_first_[k + 1] += blob_first_[k];
        run_order_.resize(runs_.size());
        std::vector<int32_t>& fill = group_fill_;
        fill.assign(blob_first_.begin(), blob_first_.end() - 1);
        for (int32_t r = 0; r < static_cast<int32_t>(runs_.size()); ++r) {
          run_order_[fill[runs_[r].blob]++] = r;
        }
        runs_grouped = true;
      }
      if (image.bytes_per_pixel == 1) {
        FillPatch<uint8_t>(image, mask, i, level.threshold);
      } else {
        FillPatch<uint16_t>(image, mask, i, level.threshold);
      }
      const RefineOutcome outcome =
          refiner_.Refine(patch_, level, saturation, options_, c, cut, irregular, out);
      if (outcome == RefineOutcome::kSplit) {
        ++stats->split_blobs;
        stats->split_parts += static_cast<int64_t>(out->size() - first);
      } else if (outcome == RefineOutcome::kFitted) {
        ++stats->fitted;
      }
    }
    // Filters on the final centroids (split parts are blobs of their own).
    size_t keep = first;
    for (size_t k = first; k < out->size(); ++k) {
      const Centroid& candidate = (*out)[k];
      if (candidate.area < options_.min_area) {
        ++stats->too_small;
        continue;
      }
      if (candidate.roundness < options_.min_roundness) {
        ++stats->not_round;
        continue;
      }
      (*out)[keep++] = candidate;
    }
    out->resize(keep);
    stats->centroids += static_cast<int64_t>(keep - first);
  }
}

}  // namespace mc
