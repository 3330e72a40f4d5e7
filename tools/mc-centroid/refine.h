#pragma once

// Second looks at the few blobs whose plain weighted centre is not enough:
//
// - Merged markers. A blob whose intensity has two or more significant
//   maxima (a maximum's "dynamic", the depth of the valley that separates it
//   from a higher one, exceeds max(4 noise SD, 10 % of the peak height)) is
//   split: a sum of pixel-integrated Gaussians, one per maximum, is fitted to
//   the blob's pixels by Levenberg-Marquardt (saturated pixels left out), and
//   each Gaussian's centre is one marker. Each part keeps the blob pixels where
//   its Gaussian dominates (area, peak, sum, roundness). An elongated blob
//   with one maximum (two small markers without a valley between them) is
//   split when two Gaussians fit it more than 3x better than one and one
//   fits worse than 2 noise SD per pixel.
// - Cut blobs. A blob clipped by the image border or a mask, or lopsided or
//   elongated with one marker (an occluder's straight cut), is refit.
//   Unsaturated: one pixel-integrated Gaussian is fitted to the pixels left,
//   pixels far darker than the fit (occluded) are dropped and the fit
//   repeated. Saturated (flat tops): a circle is fitted to its edge, points
//   where the intensity crosses the threshold between a blob pixel and a
//   background neighbour (linear interpolation), robustly (3-point
//   candidates, then Gauss-Newton on the inliers of the best one). Edge
//   points next to the border or a mask are left out; an occluder's straight
//   edge falls out as outliers.

#include <cstdint>
#include <vector>

#include "formats/stage/centroids_file.h"

namespace mc {

struct DetectorOptions;
struct ThresholdLevel;

// The pixels around one blob: its bounding box grown by kMargin.
struct BlobPatch {
  static constexpr int kMargin = 2;
  enum State : uint8_t {
    kBackground = 0,  // in the image, not masked, at or below the threshold
    kBlob = 1,        // a pixel of the blob
    kCut = 2,         // outside the image or masked: unknown
    kOther = 3,       // above the threshold but another blob's
  };
  int x0 = 0, y0 = 0;         // image coordinates of the patch's top-left pixel
  int width = 0, height = 0;  // px
  std::vector<float> value;   // pixel values (0 where cut)
  std::vector<uint8_t> state;

  void Reset(int x, int y, int w, int h);
  int Index(int px, int py) const { return py * width + px; }  // patch coordinates
};

enum class RefineOutcome { kWeighted, kSplit, kFitted };

// Workspace and code of the second looks; one per BlobDetector.
class BlobRefiner {
 public:
  // Examines the blob in `patch` whose moment-based centroid is `base` (with
  // its flags) and appends one centroid (kWeighted, kFitted) or several
  // (kSplit) to *out. `cut`: the blob touches the border or a mask.
  // `irregular`: the detector found it elongated or lopsided.
  RefineOutcome Refine(const BlobPatch& patch, const ThresholdLevel& level, int saturation,
                       const DetectorOptions& options, const Centroid& base, bool cut,
                       bool irregular, std::vector<Centroid>* out);

 private:
  struct EdgePoint {
    double x, y;  // image coordinates
    double tol;   // inlier tolerance (px)
  };
  struct Circle {
    double cx = 0, cy = 0, r = 0;
  };
  struct Component {
    double flux, cx, cy, sigma;
  };

  bool TrySplit(const BlobPatch& patch, const ThresholdLevel& level, int saturation,
                const Centroid& base, bool elongated, std::vector<Centroid>* out);
  bool TryProfileFit(const BlobPatch& patch, const ThresholdLevel& level, int saturation,
                     const Centroid& base, bool cut, Circle* circle);
  bool TryCircleFit(const BlobPatch& patch, const ThresholdLevel& level, const Centroid& base,
                    bool cut, Circle* circle);
  void CollectEdgePoints(const BlobPatch& patch, const ThresholdLevel& level);
  // Levenberg-Marquardt; false when it fails or two components coincide.
  // *cost: the sum of squared residuals (DN²) over fit_points_ pixels.
  bool FitMixture(const BlobPatch& patch, const ThresholdLevel& level, int saturation,
                  std::vector<Component>* components, double* cost);
  double MixtureCost(const BlobPatch& patch, double background, int saturation,
                     const std::vector<Component>& components);
  void PrepareProfiles(const BlobPatch& patch, const std::vector<Component>& components,
                       bool derivatives);

  std::vector<EdgePoint> edge_;
  std::vector<int32_t> order_, parent_, top_;
  std::vector<float> dynamic_;
  std::vector<int32_t> maxima_;
  std::vector<Component> components_, trial_, trial_one_;
  int fit_points_ = 0;
  std::vector<uint8_t> use_;          // pixels the profile fit may use
  const uint8_t* fit_use_ = nullptr;  // when set, FitMixture uses only these
  std::vector<uint8_t> inlier_, best_inlier_;
  std::vector<double> angles_;
  // Per component, per patch column / row: the pixel integral of the
  // Gaussian and its derivatives by the centre and sigma.
  std::vector<double> gx_, gy_, gx_c_, gy_c_, gx_s_, gy_s_;
  std::vector<int32_t> owner_;
};

}  // namespace mc
