#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace mc {

// How the virtual studio draws marker images.
struct RenderOptions {
  double peak_dn = 220;           // centre intensity of a blob of sigma 1 px (DN)
  double sigma_per_radius = 0.5;  // blob profile: Gaussian of sigma = 0.5 * radius
  double min_sigma_px = 1.0;      // the lens blurs even the smallest marker image
  double noise_dn = 2.0;          // SD of the sensor noise (DN)
  // false: noise only in a window around each blob, the rest of the image
  // exactly 0 (as after a recorder's --sparse threshold; renders 1,000
  // 10-camera frames in seconds); true: noise on every pixel.
  bool noise_everywhere = false;
  int bit_depth = 8;  // 8 or 16; 16-bit images scale the intensities by 256
};

struct RenderBlob {
  Eigen::Vector2d pixel;  // centre, OpenCV pixel convention
  double radius_px;
  double intensity_scale = 1.0;  // ghosts (reflections) are dimmer
};

// Renders one camera image from scratch. Each blob is a Gaussian integrated
// over each pixel's area (so its intensity-weighted centre is the true centre
// up to quantisation), summed where blobs overlap, then noise, saturation at
// the sensor's maximum and rounding.
//
// Allocation-free after the first call for a given image size: reuse one
// Renderer per worker thread.
class Renderer {
 public:
  Renderer(int width, int height, const RenderOptions& options);

  // `image` holds width * height pixels of bit_depth; `seed` draws the noise.
  void Render(const std::vector<RenderBlob>& blobs, uint64_t seed, void* image);

  double Sigma(double radius_px) const;

 private:
  int width_, height_;
  RenderOptions options_;
  std::vector<float> signal_;     // accumulated blob intensity, only near blobs
  std::vector<uint8_t> touched_;  // pixels inside some blob window
  std::vector<float> profile_x_, profile_y_;
  struct Window {
    int x0, x1, y0, y1;
  };
  std::vector<Window> windows_;
};

}  // namespace mc
