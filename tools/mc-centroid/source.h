#pragma once

// Where mc-centroid's images come from: a frames file (mc-record, mc-synth)
// or, for other cameras, one image sequence per camera (PGM, PNG or TIFF
// files in a directory or matching a glob, read with OpenCV).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formats/stage/frames_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/trial_info.h"

namespace mc {

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  virtual int64_t num_frames() const = 0;
  virtual const std::vector<FrameCameraInfo>& cameras() const = 0;
  // frame_rate_hz, frame_index, calibration and model to carry forward.
  virtual const TrialInfo& trial() const = 0;
  virtual FrameStatus status(int64_t frame, int camera) const = 0;
  // Reads one image (cameras()[camera].image_bytes() bytes, row-major). Safe
  // to call from several threads at once. kDamaged (with *problem) for an
  // image that cannot be decoded but leaves the rest of the trial usable;
  // throws InputError when the input as a whole is broken.
  virtual ImageReadStatus ReadImage(int64_t frame, int camera, void* pixels,
                                    std::string* problem) const = 0;
  // The same into a buffer reused from image to image, which then knows the
  // rows that may be non-zero (frames files: sparse LZ4 images are decoded
  // onto zeros).
  virtual ImageReadStatus ReadImage(int64_t frame, int camera, ImageBuffer* image,
                                    std::string* problem) const {
    image->MarkAllWritten();
    return ReadImage(frame, camera, image->data(), problem);
  }
  // Whether reads from several threads run at once: image files, and frames
  // files whose chunks the reader decodes itself (FramesReader::
  // parallel_decode: only the raw chunk reads take turns in HDF5). HDF5
  // decoding runs one call at a time, and threads taking turns at it read at
  // about half the speed of one thread here, so other frames files are read
  // by one thread.
  virtual bool parallel_reads() const = 0;
  // The paths read, for the output's provenance.
  virtual std::vector<std::string> inputs() const = 0;
  // The provenance of a stage-file input (its history is carried forward).
  virtual std::optional<Provenance> provenance() const = 0;
};

// Opens a frames file; throws InputError when it is not one, is damaged as a
// whole, or holds no frames.
std::unique_ptr<FrameSource> OpenFramesSource(const std::string& path);

struct ImageSequenceSpec {
  std::string camera_id;
  std::string pattern;  // a directory (every *.pgm, *.png, *.tif, *.tiff in it) or a glob
};

struct ImageSequenceOptions {
  std::vector<ImageSequenceSpec> cameras;
  double frame_rate_hz = 0;      // > 0
  int bit_depth = 0;             // significant bits of 16-bit files, 9-16; 0: 16 (8-bit files: 8)
  std::string calibration_path;  // optional mc.calibration YAML carried into the output
};

// The files of one camera's sequence, in natural order ("img2" before
// "img10"). Throws InputError when the pattern matches no image.
std::vector<std::string> ListImageSequence(const ImageSequenceSpec& spec);

// Opens image sequences: every camera needs the same number of images, all
// of one size and one-channel 8- or 16-bit pixels. Frame t is the t-th file
// of every camera. Throws InputError naming the file and what is wrong.
std::unique_ptr<FrameSource> OpenImageSequences(const ImageSequenceOptions& options);

}  // namespace mc
