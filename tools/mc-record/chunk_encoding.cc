#include "tools/mc-record/chunk_encoding.h"

#include <algorithm>
#include <cstring>

#include "core/util/error.h"

namespace mc {
namespace {

template <typename Pixel>
void ZeroBelow(Pixel* pixels, size_t count, Pixel threshold) {
  // Branch-free, so that the compiler vectorises it.
  for (size_t i = 0; i < count; ++i) pixels[i] = pixels[i] < threshold ? Pixel{0} : pixels[i];
}

}  // namespace

void ZeroPixelsBelow(void* pixels, size_t count, int bytes_per_pixel, int threshold) {
  if (threshold <= 0) return;
  if (bytes_per_pixel == 1) {
    if (threshold > 255) {
      std::memset(pixels, 0, count);
      return;
    }
    ZeroBelow(static_cast<uint8_t*>(pixels), count, static_cast<uint8_t>(threshold));
  } else {
    MC_CHECK(bytes_per_pixel == 2) << bytes_per_pixel << " bytes per pixel";
    ZeroBelow(static_cast<uint16_t*>(pixels), count, static_cast<uint16_t>(threshold));
  }
}

}  // namespace mc
