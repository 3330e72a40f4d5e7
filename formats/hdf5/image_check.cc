#include "formats/hdf5/image_check.h"

#include <cstring>

namespace mc::h5 {
namespace {

uint64_t Little(const uint8_t* p, int bytes) {
  uint64_t value = 0;
  for (int i = bytes - 1; i >= 0; --i) value = (value << 8) | p[i];
  return value;
}

}  // namespace

std::optional<DamagedPlace> FindDamagedGlobalHeap(std::span<const uint8_t> image) {
  // Collection header: "GCOL", version 1, 3 reserved zero bytes, the
  // collection size (8 bytes: the toolchain's files use 8-byte lengths).
  // Object: index (2), reference count (2), reserved (4), size (8), data
  // padded to 8 bytes; index 0 is the free space, its size with its header.
  constexpr uint64_t kHeader = 16;
  const uint64_t n = image.size();
  for (uint64_t at = 0; at + kHeader <= n; ++at) {
    // memmem: a pass over a large image at memory speed.
    const void* found = memmem(image.data() + at, n - at, "GCOL", 4);
    if (found == nullptr) break;
    at = static_cast<const uint8_t*>(found) - image.data();
    if (at + kHeader > n) break;
    const uint8_t* p = image.data() + at;
    if (p[4] != 1 || p[5] != 0 || p[6] != 0 || p[7] != 0) continue;
    const uint64_t size = Little(p + 8, 8);
    if (size < kHeader || size > n - at) {
      return DamagedPlace{static_cast<int64_t>(at), "a global heap collection of " +
                                                        std::to_string(size) +
                                                        " bytes that does not fit the file"};
    }
    const uint64_t end = at + size;
    for (uint64_t object = at + kHeader; end - object >= kHeader;) {
      const uint8_t* o = image.data() + object;
      const uint64_t index = Little(o, 2);
      const uint64_t object_size = Little(o + 8, 8);
      if (index == 0) {
        if (object_size < kHeader || object_size > end - object) {
          return DamagedPlace{
              static_cast<int64_t>(object),
              "a global heap free-space record of " + std::to_string(object_size) + " bytes"};
        }
        object += object_size;
        continue;
      }
      if (object_size > end - object - kHeader) {
        return DamagedPlace{static_cast<int64_t>(object),
                            "global heap object " + std::to_string(index) + " of " +
                                std::to_string(object_size) + " bytes runs past its collection"};
      }
      object += kHeader + (object_size + 7) / 8 * 8;
    }
  }
  return std::nullopt;
}

}  // namespace mc::h5
