// mc-record: synchronized capture from GigE Vision cameras (Aravis) into a
// frames file. Exit status: 0 every camera delivered every frame, 1 an error
// (bad config, camera not found, write failed), 2 a usage error, 3 recorded,
// but some camera lost frames (the summary says which and how many).

#include <hdf5.h>
#include <signal.h>

#include <cstdio>
#include <iostream>

#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/tool_main.h"
#include "formats/stage/frames_file.h"
#include "tools/mc-record/record.h"

namespace {

constexpr int kExitFramesLost = 3;

void OnStopSignal(int signal_number) { mc::RequestRecordStop(signal_number); }

// Installed before any output exists, so that AtomicOutputFile leaves these
// signals to us: SIGINT/SIGTERM stop the recording and close the file.
void InstallSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  // A file size limit must fail the write (EFBIG), not kill the recorder.
  signal(SIGXFSZ, SIG_IGN);
}

}  // namespace

// Old spellings (README "Flags"): still accepted, with a warning.
constexpr mc::FlagAlias kOldSpellings[] = {
    {"--frames", "--frame-count"},
    {"--duration", "--duration-s"},
    {"--flush-interval", "--flush-interval-s"},
    {"--camera-timeout", "--camera-timeout-s"},
};

int main(int argc, char** argv) {
  // After a failed write the file is closed where it stands (FramesWriter::
  // Keep), and under a file size limit (RLIMIT_FSIZE) even that close fails;
  // HDF5's own exit handler would then close it again and crash. Nothing is
  // left to write at exit, so it does not run. Before any other HDF5 call.
  H5dont_atexit();
  mc::RecordOptions options;
  mc::CommonOptions common;
  CLI::App app(
      "Records synchronized frames from GigE Vision cameras into a frames file.\n"
      "Examples:\n"
      "  mc-record --list\n"
      "  mc-record --config studio.yaml -o trial.frames.h5 --frame-count 300\n"
      "  mc-record --config studio.yaml -o trial.frames.h5 --duration-s 60 --compression deflate\n"
      "  mc-record --config studio.yaml -o trial.frames.h5 --compression lz4 --sparse 12\n"
      "  mc-record --recover .trial.frames.h5.tmp-1234 -o trial.frames.h5\n"
      "Exit status: 0 all frames of all cameras, 1 error, 2 usage, 3 some camera lost frames.",
      "mc-record");
  mc::AddCommonOptions(app, &common);
  bool list = false;
  std::string recover, compression = "none";
  app.add_flag("--list", list, "List the cameras found (id, vendor, model, serial, address)");
  app.add_option("--config", options.config_path, "The studio configuration (mc.record YAML)");
  app.add_option("-o,--output", options.output_path, "The frames file to write (*.frames.h5)");
  app.add_option("--frame-count", options.frames,
                 "Frames to record (0: until --duration-s or a signal)");
  app.add_option("--duration-s", options.duration_s, "Seconds to record (0: until a signal)");
  app.add_option("--compression", compression,
                 "none, deflate (in-process zlib) or lz4 (HDF5 LZ4 filter 32004; readers need "
                 "hdf5-filter-plugin)")
      ->capture_default_str();
  app.add_option("--sparse", options.writer.sparse_threshold,
                 "Zero every pixel below this value before writing (lossless at and above; "
                 "0: off); stored in the file")
      ->capture_default_str();
  app.add_option("--deflate-level", options.writer.deflate_level, "1-9")->capture_default_str();
  app.add_option("--flush-interval-s", options.flush_interval_s,
                 "Seconds between flushes; a killed recorder leaves the frames up to the last")
      ->capture_default_str();
  app.add_option("--camera-timeout-s", options.camera_timeout_s,
                 "A camera silent this long (s) while images are due is lost")
      ->capture_default_str();
  app.add_option("--recover", recover,
                 "Make a killed recorder's leftover (.NAME.tmp-PID) the regular file -o");

  InstallSignalHandlers();
  int status = 0;
  bool frames_lost = false;
  const int exit_code = mc::RunTool(app, argc, argv, &common, kOldSpellings, [&] {
    if (list) {
      std::cout << mc::ListCamerasTable() << std::flush;
      return;
    }
    if (!recover.empty()) {
      if (options.output_path.empty()) throw mc::UsageError("--recover needs -o/--output");
      mc::RecoverFramesFile(recover, options.output_path);
      MC_LOG(kInfo) << "recovered " << recover << " as " << options.output_path;
      return;
    }
    if (compression == "none") {
      options.writer.compression = mc::FrameCompression::kNone;
    } else if (compression == "deflate") {
      options.writer.compression = mc::FrameCompression::kDeflate;
    } else if (compression == "lz4") {
      options.writer.compression = mc::FrameCompression::kLz4;
    } else {
      throw mc::UsageError("--compression takes none, deflate or lz4, not '" + compression + "'");
    }
    if (options.config_path.empty()) throw mc::UsageError("give --config (or --list, --recover)");
    options.writer.num_threads = 1;
    options.compression_given = app.count("--compression") > 0;
    options.sparse_given = app.count("--sparse") > 0;
    options.command_line = mc::CommandLineString(argc, argv);
    const mc::RecordSummary summary = mc::RunRecord(options);
    if (summary.AnyMissing()) {
      MC_LOG(kWarning) << summary.Report();
      frames_lost = true;
    } else {
      MC_LOG(kInfo) << summary.Report();
    }
  });
  status = exit_code;
  if (status == 0 && frames_lost) status = kExitFramesLost;
  return status;
}
