#pragma once

// mc-record: synchronized capture from GigE Vision cameras (Aravis) into a
// frames file (formats/SPEC.md, "Frames file"). Per camera a capture thread
// (triggers, receiving, frame ids -> trigger index); a FrameAssembler matching
// the cameras' images by trigger index in a fixed ring; one writer thread
// writing each frame as direct chunks and flushing regularly. Stream buffers
// are allocated once and travel from Aravis through the ring to the writer
// and back: nothing is copied or allocated per frame.

#include <cstdint>
#include <string>
#include <vector>

#include "formats/stage/frames_file.h"

namespace mc {

struct RecordOptions {
  std::string config_path;
  std::string output_path;
  int64_t frames = 0;     // frames to record; 0: --duration-s or until SIGINT/SIGTERM
  double duration_s = 0;  // seconds to record; 0: --frame-count or until a signal
  FramesWriterOptions writer;
  // Given on the command line: then the config's compression / sparse are ignored.
  bool compression_given = false, sparse_given = false;
  double flush_interval_s = 1.0;  // the file is readable up to the last flush
  double camera_timeout_s = 2.0;  // silence (images due) after which a camera is lost
  double status_interval_s = 1.0;
  std::string command_line;

  // Throws OptionsError naming the field and the rule it breaks.
  void Validate() const;
};

struct CameraRecordSummary {
  std::string id, device_id;
  int64_t recorded = 0;  // frames with this camera's image
  int64_t missing = 0;   // frames without it (dropped, incomplete, late, lost)
  int64_t first_missing = -1;
  int64_t incomplete = 0;  // images that arrived with lost packets (among missing)
  int64_t late = 0;        // images that came after their frame was written
  int64_t skipped_triggers = 0;
  int64_t resynced = 0;
  bool lost = false;
  std::string lost_reason;
  int64_t lost_at = 0;
};

struct RecordSummary {
  std::string output_path;
  int64_t frames = 0;
  double seconds = 0;         // first trigger to last frame written
  double bytes_written = 0;   // image bytes handed to the file
  double recorder_cpu_s = 0;  // user + system CPU of the whole recorder process
  double writer_cpu_s = 0;    // the writer thread's CPU (zeroing, compressing, writing)
  double file_bytes = 0;      // the output's size on disk
  int64_t forced_frames = 0;  // frames written while a camera still lagged
  std::string stop_reason;    // "--frame-count reached", "SIGINT", ...
  std::vector<CameraRecordSummary> cameras;

  bool AnyMissing() const;
  std::string Report() const;
};

// Records until --frame-count or --duration-s is reached, or RequestRecordStop().
// Throws InputError for a bad config, a camera that cannot be found or set up,
// and a failed write (a full disk: the message names the leftover holding
// the frames up to the last flush).
RecordSummary RunRecord(const RecordOptions& options);

// The cameras Aravis finds, one per line: id, vendor, model, serial, address.
std::string ListCamerasTable();

// Async-signal-safe: asks a running RunRecord to stop cleanly.
void RequestRecordStop(int signal_number);

}  // namespace mc
