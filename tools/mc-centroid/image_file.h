#pragma once

// Image files (PGM, PNG, TIFF) for --images sequences and mask images,
// decoded by OpenCV's imgcodecs in a module that is loaded on the first read
// (mc_centroid_imgcodecs.so beside the executable, imgcodecs/module.cc):
// imgcodecs links ~140 shared libraries, and loading them at every start cost
// mc-centroid ~120-180 ms CPU, also in the runs that read only a frames file.

#include <cstdint>
#include <string>
#include <vector>

namespace mc {

struct ImageFile {
  int width = 0;
  int height = 0;
  int channels = 0;
  // Bytes per sample: 1 (8-bit unsigned), 2 (16-bit unsigned), 0 another depth.
  int sample_bytes = 0;
  std::string depth_name;  // "8-bit unsigned", "32-bit float", ... (messages)
  // Row-major, rows packed; filled for one-channel 8- or 16-bit images only.
  std::vector<uint8_t> pixels;
};

// Reads and decodes the image at `path`. Throws InputError naming the file
// when it does not exist or cannot be decoded, or naming the module when it
// cannot be loaded.
ImageFile ReadImageFile(const std::string& path);

// The module's entry point (kImageModuleSymbol): 0 decoded into *out,
// 1 the decoder failed (*error says why), 2 nothing decodable.
using ImageModuleRead = int(const char* path, ImageFile* out, std::string* error);
inline constexpr const char* kImageModuleSymbol = "mc_centroid_read_image";
inline constexpr const char* kImageModuleName = "mc_centroid_imgcodecs.so";

}  // namespace mc
