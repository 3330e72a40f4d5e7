#include "tools/mc-centroid/refine.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <numeric>

#include "core/util/error.h"
#include "tools/mc-centroid/detector.h"

namespace mc {
namespace {

constexpr int kMaxComponents = 4;
constexpr int kMaxParams = 4 * kMaxComponents;
using ParamMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxParams, kMaxParams>;
using ParamVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxParams, 1>;

constexpr double kInvSqrt2Pi = 0.39894228040143267794;

inline double NormalCdf(double u) { return 0.5 * std::erfc(-u * M_SQRT1_2); }
inline double NormalPdf(double u) { return kInvSqrt2Pi * std::exp(-0.5 * u * u); }

// The smallest noise SD the significance tests assume: 1 DN of an 8-bit
// sensor, scaled to the bit depth (images without background noise, such as
// a recorder's sparse ones, still have it near blobs).
double NoiseFloor(const ThresholdLevel& level, int saturation) {
  const double scale = std::max(1.0, (saturation + 1.0) / 256.0);
  return std::max(level.noise_sd, scale);
}

// The circle through three points; false when they are (nearly) collinear.
bool CircleThrough(double x1, double y1, double x2, double y2, double x3, double y3, double* cx,
                   double* cy, double* r) {
  const double ax = x2 - x1, ay = y2 - y1, bx = x3 - x1, by = y3 - y1;
  const double d = 2 * (ax * by - ay * bx);
  if (std::abs(d) < 1e-9) return false;
  const double a2 = ax * ax + ay * ay, b2 = bx * bx + by * by;
  const double ux = (by * a2 - ay * b2) / d, uy = (ax * b2 - bx * a2) / d;
  *cx = x1 + ux;
  *cy = y1 + uy;
  *r = std::sqrt(ux * ux + uy * uy);
  return true;
}

// Algebraic (Kasa) fit, then Gauss-Newton on the geometric distances
// (weighted by 1 / tol²), over the points whose `use` is set. False when
// degenerate.
template <typename Points>
bool FitCircle(const Points& points, const std::vector<uint8_t>& use, double* cx, double* cy,
               double* r) {
  double mx = 0, my = 0;
  int n = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!use[i]) continue;
    mx += points[i].x;
    my += points[i].y;
    ++n;
  }
  if (n < 3) return false;
  mx /= n;
  my /= n;
  double suu = 0, svv = 0, suv = 0, suuu = 0, svvv = 0, suvv = 0, svuu = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!use[i]) continue;
    const double u = points[i].x - mx, v = points[i].y - my;
    suu += u * u;
    svv += v * v;
    suv += u * v;
    suuu += u * u * u;
    svvv += v * v * v;
    suvv += u * v * v;
    svuu += v * u * u;
  }
  const double det = suu * svv - suv * suv;
  if (std::abs(det) < 1e-12) return false;
  const double bu = 0.5 * (suuu + suvv), bv = 0.5 * (svvv + svuu);
  const double uc = (bu * svv - bv * suv) / det, vc = (suu * bv - suv * bu) / det;
  double a = uc + mx, b = vc + my;
  double radius = std::sqrt(uc * uc + vc * vc + (suu + svv) / n);
  for (int iteration = 0; iteration < 20; ++iteration) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < points.size(); ++i) {
      if (!use[i]) continue;
      const double dx = points[i].x - a, dy = points[i].y - b;
      const double d = std::max(1e-9, std::hypot(dx, dy));
      const Eigen::Vector3d j(-dx / d, -dy / d, -1.0);
      const double weight = 1.0 / (points[i].tol * points[i].tol);
      jtj += weight * j * j.transpose();
      jtr += weight * j * (d - radius);
    }
    const Eigen::Vector3d step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) return false;
    a += step(0);
    b += step(1);
    radius += step(2);
    if (step.head<2>().norm() < 1e-7) break;
  }
  if (!std::isfinite(a) || !std::isfinite(b) || !(radius > 0)) return false;
  *cx = a;
  *cy = b;
  *r = radius;
  return true;
}

// The angle (radians) of the smallest sector holding every used point, seen
// from (cx, cy).
template <typename Points>
double ArcSpan(const Points& points, const std::vector<uint8_t>& use, double cx, double cy,
               std::vector<double>* angles) {
  angles->clear();
  for (size_t i = 0; i < points.size(); ++i) {
    if (use[i]) angles->push_back(std::atan2(points[i].y - cy, points[i].x - cx));
  }
  if (angles->size() < 2) return 0;
  std::sort(angles->begin(), angles->end());
  double gap = angles->front() + 2 * M_PI - angles->back();
  for (size_t i = 1; i < angles->size(); ++i) gap = std::max(gap, (*angles)[i] - (*angles)[i - 1]);
  return 2 * M_PI - gap;
}

// Whether the fits use patch pixel p: known (blob or background), not
// saturated, and not left out by `use` (when given).
inline bool Fitted(const BlobPatch& patch, int p, int saturation, const uint8_t* use) {
  const uint8_t s = patch.state[p];
  return (s == BlobPatch::kBlob || s == BlobPatch::kBackground) && patch.value[p] < saturation &&
         (use == nullptr || use[p]);
}

// A component's pixel integrals per patch column (x) and row (y), and their
// derivatives by the centre (_c) and sigma (_s): BlobRefiner's gx_ ... gy_s_.
struct Profiles {
  const double *gx, *gy, *gx_c, *gy_c, *gx_s, *gy_s;
};

// The Gauss-Newton normal equations of K components over the fitted pixels
// into the lower triangle of *jtj and *jtr. K fixed: the sums stay in
// registers (they were loads and stores per pixel, half of the fits' time);
// every sum adds the same terms in the same order as before, so the same
// bits.
template <int K, typename Component>
void AccumulateNormalEquations(const Profiles& g, const BlobPatch& patch, double background,
                               int saturation, const uint8_t* fit_use,
                               const std::vector<Component>& components, ParamMatrix* jtj,
                               ParamVector* jtr) {
  constexpr int kParams = 4 * K;
  double a[kParams][kParams] = {};
  double b[kParams] = {};
  double row[kParams];
  for (int py = 0; py < patch.height; ++py) {
    for (int px = 0; px < patch.width; ++px) {
      const int p = patch.Index(px, py);
      if (!Fitted(patch, p, saturation, fit_use)) continue;
      double model = background;
#pragma GCC unroll 4
      for (int k = 0; k < K; ++k) {
        const Component& c = components[k];
        const double gx = g.gx[k * patch.width + px], gy = g.gy[k * patch.height + py];
        model += c.flux * gx * gy;
        row[4 * k + 0] = gx * gy;
        row[4 * k + 1] = c.flux * g.gx_c[k * patch.width + px] * gy;
        row[4 * k + 2] = c.flux * gx * g.gy_c[k * patch.height + py];
        row[4 * k + 3] =
            c.flux * (g.gx_s[k * patch.width + px] * gy + gx * g.gy_s[k * patch.height + py]);
      }
      const double r = patch.value[p] - model;
      // Unrolled whole (-O2 would not): each sum its own register.
#pragma GCC unroll 16
      for (int i = 0; i < kParams; ++i) {
        const double ri = row[i];
#pragma GCC unroll 16
        for (int j = 0; j <= i; ++j) a[i][j] += ri * row[j];
        b[i] += ri * r;
      }
    }
  }
  for (int i = 0; i < kParams; ++i) {
    for (int j = 0; j <= i; ++j) (*jtj)(i, j) = a[i][j];
    (*jtr)(i) = b[i];
  }
}

}  // namespace

void BlobPatch::Reset(int x, int y, int w, int h) {
  x0 = x;
  y0 = y;
  width = w;
  height = h;
  const size_t n = static_cast<size_t>(w) * h;
  value.assign(n, 0.0f);
  state.assign(n, kCut);
}

RefineOutcome BlobRefiner::Refine(const BlobPatch& patch, const ThresholdLevel& level,
                                  int saturation, const DetectorOptions& options,
                                  const Centroid& base, bool cut, bool irregular,
                                  std::vector<Centroid>* out) {
  const bool elongated = base.roundness < options.refine_roundness;
  if (options.split_merged && irregular && base.area >= 6 &&
      TrySplit(patch, level, saturation, base, elongated, out)) {
    return RefineOutcome::kSplit;
  }
  if (options.fit_partial && (cut || irregular)) {
    Circle circle;
    // Unsaturated blobs: their intensity profile; saturated (flat) ones:
    // their edge.
    const bool saturated = (base.flags & kCentroidSaturated) != 0;
    if ((!saturated && TryProfileFit(patch, level, saturation, base, cut, &circle)) ||
        TryCircleFit(patch, level, base, cut, &circle)) {
      Centroid fitted = base;
      fitted.x = static_cast<float>(circle.cx);
      fitted.y = static_cast<float>(circle.cy);
      fitted.radius = static_cast<float>(circle.r);
      out->push_back(fitted);
      return RefineOutcome::kFitted;
    }
  }
  out->push_back(base);
  return RefineOutcome::kWeighted;
}

// ---------------------------------------------------------------------------
// Fits of cut blobs

bool BlobRefiner::TryProfileFit(const BlobPatch& patch, const ThresholdLevel& level, int saturation,
                                const Centroid& base, bool cut, Circle* circle) {
  const double t = level.threshold;
  const double background = std::min(level.background, t - 1.0);
  const double noise = NoiseFloor(level, saturation);
  const double height = std::max(1.0, base.peak - background);
  const double ratio = std::max(1.5, height / std::max(1.0, t - background));
  const double sigma = std::max(0.7, base.radius / std::sqrt(2.0 * std::log(ratio)));
  std::vector<Component>& one = trial_one_;
  one = {{height * 2 * M_PI * sigma * sigma, base.x, base.y, sigma}};
  const int n = patch.width * patch.height;
  use_.assign(n, 1);
  fit_use_ = use_.data();
  int rejected = 0;
  bool ok = false;
  double cost = 0;
  // An occluder only takes light away: pixels far darker than the fitted
  // profile are hidden, left out, and the profile fitted again.
  for (int round = 0; round < 8; ++round) {
    ok = FitMixture(patch, level, saturation, &one, &cost);
    if (!ok) break;
    PrepareProfiles(patch, one, false);
    int changed = 0;
    for (int p = 0; p < n; ++p) {
      const uint8_t s = patch.state[p];
      if (!use_[p] || (s != BlobPatch::kBlob && s != BlobPatch::kBackground)) continue;
      const int px = p % patch.width, py = p / patch.width;
      const double model = one[0].flux * gx_[px] * gy_[py];
      if (patch.value[p] - background < model - std::max(4.0 * noise, 0.15 * model)) {
        use_[p] = 0;
        ++changed;
      }
    }
    rejected += changed;
    if (changed == 0) break;
  }
  fit_use_ = nullptr;
  if (!ok || (!cut && rejected < 3)) return false;
  if (cost > fit_points_ * std::pow(3 * noise + 0.05 * height, 2)) return false;  // not a Gaussian
  const Component& c = one[0];
  const double amplitude = c.flux / (2 * M_PI * c.sigma * c.sigma);
  circle->cx = c.cx;
  circle->cy = c.cy;
  circle->r =
      c.sigma * std::sqrt(2.0 * std::log(std::max(1.0, amplitude / std::max(1.0, t - background))));
  return true;
}

void BlobRefiner::CollectEdgePoints(const BlobPatch& patch, const ThresholdLevel& level) {
  edge_.clear();
  const double t = level.threshold;
  const double noise = std::max(level.noise_sd, 1.0);
  static constexpr int kDx[4] = {1, -1, 0, 0}, kDy[4] = {0, 0, 1, -1};
  for (int py = 1; py + 1 < patch.height; ++py) {
    for (int px = 1; px + 1 < patch.width; ++px) {
      const int p = patch.Index(px, py);
      if (patch.state[p] != BlobPatch::kBlob) continue;
      const double ip = patch.value[p];
      for (int k = 0; k < 4; ++k) {
        const int q = patch.Index(px + kDx[k], py + kDy[k]);
        if (patch.state[q] != BlobPatch::kBackground) continue;
        const double iq = patch.value[q];
        const double drop = std::max(1.0, ip - iq);
        const double f = std::clamp((ip - t) / drop, 0.0, 1.0);
        edge_.push_back({patch.x0 + px + f * kDx[k], patch.y0 + py + f * kDy[k],
                         std::max(0.2, 2.0 * noise / drop)});
      }
    }
  }
}

bool BlobRefiner::TryCircleFit(const BlobPatch& patch, const ThresholdLevel& level,
                               const Centroid& base, bool cut, Circle* circle) {
  CollectEdgePoints(patch, level);
  const size_t n = edge_.size();
  if (n < 6) return false;
  const double max_radius = 3.0 * (base.radius + 1.0);
  inlier_.assign(n, 0);
  best_inlier_.assign(n, 0);
  size_t best_count = 0;
  double best_cost = 0;
  Circle best;
  // Candidates from three points spread over the edge (deterministic).
  uint64_t state = 0x9E3779B97F4A7C15ULL ^ n;
  auto next = [&state](size_t bound) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<size_t>((state >> 33) % bound);
  };
  const int tries = static_cast<int>(std::min<size_t>(150, n * n));
  for (int attempt = 0; attempt < tries; ++attempt) {
    const size_t i = next(n), j = next(n), k = next(n);
    if (i == j || j == k || i == k) continue;
    Circle c;
    if (!CircleThrough(edge_[i].x, edge_[i].y, edge_[j].x, edge_[j].y, edge_[k].x, edge_[k].y,
                       &c.cx, &c.cy, &c.r) ||
        c.r < 0.5 || c.r > max_radius) {
      continue;
    }
    size_t count = 0;
    double cost = 0;
    for (size_t m = 0; m < n; ++m) {
      const double residual = std::abs(std::hypot(edge_[m].x - c.cx, edge_[m].y - c.cy) - c.r);
      if (residual <= edge_[m].tol) {
        ++count;
        cost += residual / edge_[m].tol;
      }
    }
    if (count > best_count || (count == best_count && cost < best_cost)) {
      best_count = count;
      best_cost = cost;
      best = c;
    }
  }
  if (best_count < 6) return false;
  // Refine on the inliers, twice (the inlier set may change once).
  Circle fit = best;
  for (int round = 0; round < 2; ++round) {
    for (size_t m = 0; m < n; ++m) {
      inlier_[m] =
          std::abs(std::hypot(edge_[m].x - fit.cx, edge_[m].y - fit.cy) - fit.r) <= edge_[m].tol;
    }
    if (!FitCircle(edge_, inlier_, &fit.cx, &fit.cy, &fit.r)) return false;
  }
  size_t inliers = 0;
  for (size_t m = 0; m < n; ++m) {
    inlier_[m] =
        std::abs(std::hypot(edge_[m].x - fit.cx, edge_[m].y - fit.cy) - fit.r) <= edge_[m].tol;
    inliers += inlier_[m];
  }
  if (inliers < 6 || fit.r < 0.5 || fit.r > max_radius) return false;
  const double span = ArcSpan(edge_, inlier_, fit.cx, fit.cy, &angles_);
  if (span < (cut ? 2.0 * M_PI / 3 : 5.0 * M_PI / 6)) return false;
  // Nothing cut off: keep the weighted centre.
  if (!cut && (n - inliers < 3 || n - inliers < 0.1 * n)) return false;
  // The circle must hold the blob (a merged pair or an ellipse does not fit).
  for (int py = 0; py < patch.height; ++py) {
    for (int px = 0; px < patch.width; ++px) {
      if (patch.state[patch.Index(px, py)] != BlobPatch::kBlob) continue;
      if (std::hypot(patch.x0 + px - fit.cx, patch.y0 + py - fit.cy) > fit.r + 1.0) return false;
    }
  }
  *circle = fit;
  return true;
}

// ---------------------------------------------------------------------------
// Splitting merged blobs

bool BlobRefiner::TrySplit(const BlobPatch& patch, const ThresholdLevel& level, int saturation,
                           const Centroid& base, bool elongated, std::vector<Centroid>* out) {
  const int n = patch.width * patch.height;
  const double t = level.threshold;
  // 1. Maxima and their dynamics: flood the blob from its brightest pixel
  // down; where two regions meet, the one with the lower peak ends, and its
  // peak's dynamic is that peak minus the meeting level.
  order_.clear();
  for (int p = 0; p < n; ++p) {
    if (patch.state[p] == BlobPatch::kBlob) order_.push_back(p);
  }
  std::sort(order_.begin(), order_.end(), [&](int32_t a, int32_t b) {
    return patch.value[a] != patch.value[b] ? patch.value[a] > patch.value[b] : a < b;
  });
  parent_.assign(n, -1);
  top_.assign(n, -1);  // per region root: its peak pixel
  dynamic_.assign(n, -1.0f);
  auto find = [this](int32_t p) {
    while (parent_[p] != p) {
      parent_[p] = parent_[parent_[p]];
      p = parent_[p];
    }
    return p;
  };
  for (int32_t p : order_) {
    parent_[p] = p;
    top_[p] = p;
    const int px = p % patch.width, py = p / patch.width;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const int qx = px + dx, qy = py + dy;
        if (qx < 0 || qy < 0 || qx >= patch.width || qy >= patch.height) continue;
        const int q = patch.Index(qx, qy);
        if (parent_[q] < 0) continue;
        int32_t rp = find(p), rq = find(q);
        if (rp == rq) continue;
        // The region whose peak is lower (later in the order) ends here.
        const int32_t tp = top_[rp], tq = top_[rq];
        const bool p_lower =
            patch.value[tp] < patch.value[tq] || (patch.value[tp] == patch.value[tq] && tp > tq);
        const int32_t lower = p_lower ? rp : rq, higher = p_lower ? rq : rp;
        dynamic_[top_[lower]] = patch.value[top_[lower]] - patch.value[p];
        parent_[lower] = higher;
      }
    }
  }
  const double peak = patch.value[order_.front()];
  const double h = std::max(4.0 * NoiseFloor(level, saturation), 0.1 * (peak - t));
  maxima_.clear();
  maxima_.push_back(order_.front());  // the global maximum never ends
  for (int32_t p : order_) {
    if (p != order_.front() && dynamic_[p] >= h) maxima_.push_back(p);
  }
  bool fitted = false;
  int k_count = 0;
  if (maxima_.size() >= 2) {
    std::stable_sort(maxima_.begin() + 1, maxima_.end(),
                     [&](int32_t a, int32_t b) { return dynamic_[a] > dynamic_[b]; });
    if (maxima_.size() > static_cast<size_t>(kMaxComponents)) maxima_.resize(kMaxComponents);
    k_count = static_cast<int>(maxima_.size());
    // 2. Start values: each maximum's 3x3 weighted centre, a common sigma
    // from the blob's area, a flux from the peak.
    const double background = std::min(level.background, t - 1.0);
    const double radius_part = std::sqrt(base.area / (k_count * M_PI));
    components_.clear();
    for (int32_t m : maxima_) {
      const int mx = m % patch.width, my = m / patch.width;
      double sw = 0, sx = 0, sy = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int qx = mx + dx, qy = my + dy;
          if (qx < 0 || qy < 0 || qx >= patch.width || qy >= patch.height) continue;
          const int q = patch.Index(qx, qy);
          if (patch.state[q] != BlobPatch::kBlob) continue;
          const double w = patch.value[q] - t;
          sw += w;
          sx += w * qx;
          sy += w * qy;
        }
      }
      const double height = std::max(1.0, patch.value[m] - background);
      const double ratio = std::max(1.5, height / std::max(1.0, t - background));
      const double sigma = std::max(0.7, radius_part / std::sqrt(2.0 * std::log(ratio)));
      components_.push_back(
          {height * 2 * M_PI * sigma * sigma, patch.x0 + sx / sw, patch.y0 + sy / sw, sigma});
    }
    // 3. Fit; a failed fit falls back to the nearest-maximum partition below.
    double cost = 0;
    fitted = FitMixture(patch, level, saturation, &components_, &cost);
    if (!fitted) {
      for (int k = 0; k < k_count; ++k) {
        components_[k].cx = patch.x0 + maxima_[k] % patch.width;
        components_[k].cy = patch.y0 + maxima_[k] / patch.width;
      }
    }
  } else {
    // One maximum, but elongated: two markers closer than the valley's
    // resolution still make a blob that one Gaussian fits badly and two fit
    // well. Compare both fits.
    if (!elongated) return false;
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
    for (int32_t p : order_) {
      const double x = patch.x0 + p % patch.width, y = patch.y0 + p / patch.width;
      const double w = patch.value[p] - t;
      sw += w;
      sx += w * x;
      sy += w * y;
      sxx += w * x * x;
      sxy += w * x * y;
      syy += w * y * y;
    }
    const double mx = sx / sw, my = sy / sw;
    const double vxx = sxx / sw - mx * mx, vyy = syy / sw - my * my, vxy = sxy / sw - mx * my;
    const double half = 0.5 * (vxx + vyy);
    const double disc = std::sqrt(std::max(0.0, 0.25 * (vxx - vyy) * (vxx - vyy) + vxy * vxy));
    const double l1 = half + disc, l2 = std::max(0.0, half - disc);
    const double angle = 0.5 * std::atan2(2 * vxy, vxx - vyy);
    const double ux = std::cos(angle), uy = std::sin(angle);
    const double background = std::min(level.background, t - 1.0);
    const double sigma = std::max(0.7, 1.2 * std::sqrt(l2));
    const double flux = std::max(1.0, peak - background) * 2 * M_PI * sigma * sigma;
    std::vector<Component>& one = trial_one_;
    one = {{flux, mx, my, sigma}};
    double cost_one = 0, cost_two = 0;
    if (!FitMixture(patch, level, saturation, &one, &cost_one)) return false;
    const double offset = std::sqrt(std::max(l1 - l2, 0.25));
    components_ = {{0.6 * flux, mx - offset * ux, my - offset * uy, sigma},
                   {0.6 * flux, mx + offset * ux, my + offset * uy, sigma}};
    if (!FitMixture(patch, level, saturation, &components_, &cost_two)) return false;
    const double noise = NoiseFloor(level, saturation);
    const Component &a = components_[0], &b = components_[1];
    const double separation = std::hypot(a.cx - b.cx, a.cy - b.cy);
    if (!(cost_one > 3 * cost_two && cost_one > 4 * noise * noise * fit_points_ &&
          separation >= 0.8 * 0.5 * (a.sigma + b.sigma) &&
          std::min(a.flux, b.flux) >= 0.2 * std::max(a.flux, b.flux))) {
      return false;
    }
    k_count = 2;
    fitted = true;
  }

  // 4. Parts: each blob pixel goes to the component that dominates it (the
  // fitted model), or to the nearest maximum.
  owner_.assign(n, -1);
  if (fitted) PrepareProfiles(patch, components_, false);
  for (int32_t p : order_) {
    const int px = p % patch.width, py = p / patch.width;
    int best = -1;
    double best_value = 0;
    for (int k = 0; k < k_count; ++k) {
      double v;
      if (fitted) {
        v = components_[k].flux * gx_[k * patch.width + px] * gy_[k * patch.height + py];
      } else {
        const double dx = patch.x0 + px - components_[k].cx, dy = patch.y0 + py - components_[k].cy;
        v = -(dx * dx + dy * dy);
      }
      if (best < 0 || v > best_value) {
        best_value = v;
        best = k;
      }
    }
    owner_[p] = best;
  }
  const size_t first = out->size();
  for (int k = 0; k < k_count; ++k) {
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, peak_k = 0;
    int area = 0;
    for (int32_t p : order_) {
      if (owner_[p] != k) continue;
      const double x = patch.x0 + p % patch.width, y = patch.y0 + p / patch.width;
      const double w = patch.value[p] - t;
      ++area;
      sw += w;
      sx += w * x;
      sy += w * y;
      sxx += w * x * x;
      sxy += w * x * y;
      syy += w * y * y;
      peak_k = std::max<double>(peak_k, patch.value[p]);
    }
    if (area == 0) continue;
    Centroid part = base;
    const double mx = sx / sw, my = sy / sw;
    part.x = static_cast<float>(fitted ? components_[k].cx : mx);
    part.y = static_cast<float>(fitted ? components_[k].cy : my);
    part.area = static_cast<float>(area);
    part.peak = static_cast<float>(peak_k);
    part.sum_intensity = static_cast<float>(sw);
    part.radius = static_cast<float>(std::sqrt(area / M_PI));
    const double vxx = sxx / sw - mx * mx, vyy = syy / sw - my * my, vxy = sxy / sw - mx * my;
    const double half = 0.5 * (vxx + vyy);
    const double disc = std::sqrt(std::max(0.0, 0.25 * (vxx - vyy) * (vxx - vyy) + vxy * vxy));
    const double l1 = half + disc, l2 = std::max(0.0, half - disc);
    part.roundness = static_cast<float>(l1 > 0 ? std::sqrt(l2 / l1) : 1.0);
    part.flags = (base.flags & ~kCentroidSaturated) | kCentroidSplit;
    if (peak_k >= saturation) part.flags |= kCentroidSaturated;
    out->push_back(part);
  }
  if (out->size() - first < 2) {  // one component took every pixel: not a pair after all
    out->resize(first);
    return false;
  }
  return true;
}

void BlobRefiner::PrepareProfiles(const BlobPatch& patch, const std::vector<Component>& components,
                                  bool derivatives) {
  const int k_count = static_cast<int>(components.size());
  gx_.resize(static_cast<size_t>(k_count) * patch.width);
  gy_.resize(static_cast<size_t>(k_count) * patch.height);
  if (derivatives) {
    gx_c_.resize(gx_.size());
    gx_s_.resize(gx_.size());
    gy_c_.resize(gy_.size());
    gy_s_.resize(gy_.size());
  }
  for (int k = 0; k < k_count; ++k) {
    const Component& c = components[k];
    const double inv = 1.0 / c.sigma;
    // Pixel i spans [i - 0.5, i + 0.5]: its upper edge is the next one's
    // lower edge (the same double: both are exact half-integers), so each
    // edge's erfc and exp are computed once, not twice.
    auto fill = [&](int count, int origin, double centre, double* g, double* g_c, double* g_s) {
      double lo = (origin - 0.5 - centre) * inv;
      double cdf_lo = NormalCdf(lo), phi_lo = derivatives ? NormalPdf(lo) : 0.0;
      for (int i = 0; i < count; ++i) {
        const double hi = (origin + i + 0.5 - centre) * inv;
        const double cdf_hi = NormalCdf(hi);
        g[i] = cdf_hi - cdf_lo;
        if (derivatives) {
          const double phi_hi = NormalPdf(hi);
          g_c[i] = -(phi_hi - phi_lo) * inv;
          g_s[i] = -(phi_hi * hi - phi_lo * lo) * inv;
          phi_lo = phi_hi;
        }
        lo = hi;
        cdf_lo = cdf_hi;
      }
    };
    fill(patch.width, patch.x0, c.cx, &gx_[k * patch.width],
         derivatives ? &gx_c_[k * patch.width] : nullptr,
         derivatives ? &gx_s_[k * patch.width] : nullptr);
    fill(patch.height, patch.y0, c.cy, &gy_[k * patch.height],
         derivatives ? &gy_c_[k * patch.height] : nullptr,
         derivatives ? &gy_s_[k * patch.height] : nullptr);
  }
}

double BlobRefiner::MixtureCost(const BlobPatch& patch, double background, int saturation,
                                const std::vector<Component>& components) {
  PrepareProfiles(patch, components, false);
  const int k_count = static_cast<int>(components.size());
  double cost = 0;
  for (int py = 0; py < patch.height; ++py) {
    for (int px = 0; px < patch.width; ++px) {
      const int p = patch.Index(px, py);
      if (!Fitted(patch, p, saturation, fit_use_)) continue;
      double model = background;
      for (int k = 0; k < k_count; ++k) {
        model += components[k].flux * gx_[k * patch.width + px] * gy_[k * patch.height + py];
      }
      const double r = patch.value[p] - model;
      cost += r * r;
    }
  }
  return cost;
}

bool BlobRefiner::FitMixture(const BlobPatch& patch, const ThresholdLevel& level, int saturation,
                             std::vector<Component>* components, double* final_cost) {
  const int k_count = static_cast<int>(components->size());
  MC_CHECK(k_count >= 1 && k_count <= kMaxComponents) << k_count << " components";
  const int params = 4 * k_count;
  const double background = std::min(level.background, level.threshold - 1.0);
  int data = 0;
  for (int p = 0; p < patch.width * patch.height; ++p) {
    if (Fitted(patch, p, saturation, fit_use_)) ++data;
  }
  fit_points_ = data;
  if (data < params + 2) return false;
  auto valid = [&](const std::vector<Component>& c) {
    for (const Component& k : c) {
      if (!(k.flux > 0) || !(k.sigma > 0.3) || k.sigma > patch.width + patch.height ||
          k.cx < patch.x0 || k.cy < patch.y0 || k.cx > patch.x0 + patch.width - 1 ||
          k.cy > patch.y0 + patch.height - 1) {
        return false;
      }
    }
    return true;
  };
  double cost = MixtureCost(patch, background, saturation, *components);
  double lambda = 1e-3;
  ParamMatrix jtj(params, params);
  ParamVector jtr(params), step(params);
  bool converged = false;
  for (int iteration = 0; iteration < 100 && !converged; ++iteration) {
    PrepareProfiles(patch, *components, true);
    const Profiles profiles{gx_.data(),   gy_.data(),   gx_c_.data(),
                            gy_c_.data(), gx_s_.data(), gy_s_.data()};
    // One instance per component count (normal equations in registers).
    static constexpr decltype(&AccumulateNormalEquations<1, Component>) kAccumulate[] = {
        nullptr, &AccumulateNormalEquations<1, Component>, &AccumulateNormalEquations<2, Component>,
        &AccumulateNormalEquations<3, Component>, &AccumulateNormalEquations<4, Component>};
    static_assert(std::size(kAccumulate) == kMaxComponents + 1);
    kAccumulate[k_count](profiles, patch, background, saturation, fit_use_, *components, &jtj,
                         &jtr);
    for (int i = 0; i < params; ++i) {
      for (int j = 0; j < i; ++j) jtj(j, i) = jtj(i, j);
    }
    bool improved = false;
    while (!improved) {
      ParamMatrix damped = jtj;
      for (int i = 0; i < params; ++i) damped(i, i) += lambda * (jtj(i, i) + 1e-12);
      step = damped.ldlt().solve(jtr);
      if (!step.allFinite()) return false;
      trial_ = *components;
      double centre_move = 0;
      for (int k = 0; k < k_count; ++k) {
        trial_[k].flux += step(4 * k + 0);
        trial_[k].cx += step(4 * k + 1);
        trial_[k].cy += step(4 * k + 2);
        trial_[k].sigma += step(4 * k + 3);
        centre_move = std::max(centre_move, std::hypot(step(4 * k + 1), step(4 * k + 2)));
      }
      if (valid(trial_)) {
        const double trial_cost = MixtureCost(patch, background, saturation, trial_);
        if (trial_cost <= cost) {
          const double gain = cost - trial_cost;
          *components = trial_;
          cost = trial_cost;
          lambda = std::max(lambda / 3, 1e-9);
          improved = true;
          if (centre_move < 1e-6 || gain <= 1e-12 * (cost + 1)) converged = true;
          break;
        }
      }
      lambda *= 4;
      if (lambda > 1e10) {
        converged = true;  // no step improves: at the minimum
        break;
      }
    }
  }
  if (!valid(*components)) return false;
  *final_cost = cost;
  for (int a = 0; a < k_count; ++a) {
    for (int b = a + 1; b < k_count; ++b) {
      const Component &ca = (*components)[a], &cb = (*components)[b];
      if (std::hypot(ca.cx - cb.cx, ca.cy - cb.cy) < 0.5 * std::min(ca.sigma, cb.sigma))
        return false;  // two Gaussians fitted onto one marker
    }
  }
  return true;
}

}  // namespace mc
