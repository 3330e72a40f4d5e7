#include "tools/mc-synth/render.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

namespace mc {
namespace {

// Integral of a unit Gaussian of sigma s centred at mu over [i - 0.5, i + 0.5].
inline double PixelIntegral(int i, double mu, double inv_sigma_sqrt2) {
  return 0.5 *
         (std::erf((i + 0.5 - mu) * inv_sigma_sqrt2) - std::erf((i - 0.5 - mu) * inv_sigma_sqrt2));
}

template <typename Pixel>
void Store(Pixel* image, int index, double value, double max_value) {
  image[index] = static_cast<Pixel>(std::clamp(std::round(value), 0.0, max_value));
}

}  // namespace

Renderer::Renderer(int width, int height, const RenderOptions& options)
    : width_(width),
      height_(height),
      options_(options),
      signal_(static_cast<size_t>(width) * height, 0.0f),
      touched_(static_cast<size_t>(width) * height, 0) {}

double Renderer::Sigma(double radius_px) const {
  return std::max(options_.min_sigma_px, options_.sigma_per_radius * radius_px);
}

void Renderer::Render(const std::vector<RenderBlob>& blobs, uint64_t seed, void* image) {
  const bool wide = options_.bit_depth > 8;
  const double scale = wide ? 256.0 : 1.0;
  const double max_value = wide ? 65535.0 : 255.0;
  const size_t bytes = static_cast<size_t>(width_) * height_ * (wide ? 2 : 1);
  std::memset(image, 0, bytes);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, options_.noise_dn * scale);

  // 1. Accumulate the signal of every blob in its window.
  windows_.clear();
  for (const RenderBlob& blob : blobs) {
    const double sigma = Sigma(blob.radius_px);
    const int half = static_cast<int>(std::ceil(4 * sigma)) + 2;
    Window w{std::max(0, static_cast<int>(std::floor(blob.pixel.x())) - half),
             std::min(width_ - 1, static_cast<int>(std::ceil(blob.pixel.x())) + half),
             std::max(0, static_cast<int>(std::floor(blob.pixel.y())) - half),
             std::min(height_ - 1, static_cast<int>(std::ceil(blob.pixel.y())) + half)};
    if (w.x0 > w.x1 || w.y0 > w.y1) continue;
    windows_.push_back(w);
    // Total intensity so that a blob of sigma 1 peaks near peak_dn; larger
    // blobs collect proportionally more light (their area grows).
    const double total = options_.peak_dn * 2 * M_PI * sigma * sigma * blob.intensity_scale * scale;
    const double k = 1.0 / (sigma * std::sqrt(2.0));
    profile_x_.resize(w.x1 - w.x0 + 1);
    profile_y_.resize(w.y1 - w.y0 + 1);
    for (int x = w.x0; x <= w.x1; ++x) profile_x_[x - w.x0] = PixelIntegral(x, blob.pixel.x(), k);
    for (int y = w.y0; y <= w.y1; ++y) profile_y_[y - w.y0] = PixelIntegral(y, blob.pixel.y(), k);
    for (int y = w.y0; y <= w.y1; ++y) {
      float* row = signal_.data() + static_cast<size_t>(y) * width_;
      const float py = static_cast<float>(total * profile_y_[y - w.y0]);
      for (int x = w.x0; x <= w.x1; ++x) row[x] += py * profile_x_[x - w.x0];
    }
  }

  // 2. Noise and quantisation, once per pixel, then clear the scratch.
  auto finish = [&](auto* pixels) {
    if (options_.noise_everywhere && options_.noise_dn > 0) {
      for (int i = 0; i < width_ * height_; ++i) {
        Store(pixels, i, signal_[i] + noise(rng), max_value);
        signal_[i] = 0;
      }
      return;
    }
    for (const Window& w : windows_) {
      for (int y = w.y0; y <= w.y1; ++y) {
        const size_t row = static_cast<size_t>(y) * width_;
        for (int x = w.x0; x <= w.x1; ++x) {
          if (touched_[row + x]) continue;
          touched_[row + x] = 1;
          const double n = options_.noise_dn > 0 ? noise(rng) : 0.0;
          Store(pixels, static_cast<int>(row + x), signal_[row + x] + n, max_value);
        }
      }
    }
    for (const Window& w : windows_) {
      for (int y = w.y0; y <= w.y1; ++y) {
        const size_t row = static_cast<size_t>(y) * width_;
        std::fill(signal_.begin() + row + w.x0, signal_.begin() + row + w.x1 + 1, 0.0f);
        std::fill(touched_.begin() + row + w.x0, touched_.begin() + row + w.x1 + 1, 0);
      }
    }
  };
  if (wide) {
    finish(static_cast<uint16_t*>(image));
  } else {
    finish(static_cast<uint8_t*>(image));
  }
}

}  // namespace mc
