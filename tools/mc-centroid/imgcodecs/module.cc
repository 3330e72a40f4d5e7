// mc_centroid_imgcodecs.so: OpenCV's image decoders behind one C entry point,
// loaded by mc-centroid only when it reads an image file (image_file.h).

#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "tools/mc-centroid/image_file.h"

namespace {

const char* DepthName(int depth) {
  switch (depth) {
    case CV_8U:
      return "8-bit unsigned";
    case CV_8S:
      return "8-bit signed";
    case CV_16U:
      return "16-bit unsigned";
    case CV_16S:
      return "16-bit signed";
    case CV_32S:
      return "32-bit integer";
    case CV_32F:
      return "32-bit float";
    case CV_64F:
      return "64-bit float";
    default:
      return "unknown";
  }
}

}  // namespace

extern "C" __attribute__((visibility("default"))) int mc_centroid_read_image(const char* path,
                                                                             mc::ImageFile* out,
                                                                             std::string* error) {
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    *error = e.msg;
    return 1;
  }
  if (image.empty()) return 2;
  out->width = image.cols;
  out->height = image.rows;
  out->channels = image.channels();
  out->sample_bytes = image.depth() == CV_8U ? 1 : (image.depth() == CV_16U ? 2 : 0);
  out->depth_name = DepthName(image.depth());
  out->pixels.clear();
  if (out->channels == 1 && out->sample_bytes > 0) {
    const size_t row_bytes = static_cast<size_t>(image.cols) * out->sample_bytes;
    out->pixels.resize(row_bytes * image.rows);
    for (int y = 0; y < image.rows; ++y) {
      std::memcpy(out->pixels.data() + y * row_bytes, image.ptr(y), row_bytes);
    }
  }
  return 0;
}
