#include "tools/mc-record/record.h"

#include <arv.h>
#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>

#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "formats/calibration/calibration_file.h"
#include "formats/hdf5/lz4_chunk.h"
#include "formats/stage/stage_provenance.h"
#include "formats/yaml/yaml_fields.h"
#include "tools/mc-record/camera_capture.h"
#include "tools/mc-record/camera_device.h"
#include "tools/mc-record/chunk_encoding.h"
#include "tools/mc-record/frame_assembler.h"
#include "tools/mc-record/record_config.h"

namespace mc {
namespace {

using Clock = std::chrono::steady_clock;

std::atomic<int> g_stop_signal{0};

double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6 + usage.ru_stime.tv_sec +
         usage.ru_stime.tv_usec * 1e-6;
}

double ThreadCpuSeconds() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + static_cast<double>(now.tv_nsec) * 1e-9;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Checks the calibration against the config: every recorded camera must be
// calibrated (stage files name cameras by the calibration's id).
std::string CalibrationText(const RecordConfig& config) {
  if (config.calibration_path.empty()) return "";
  const Calibration calibration = ReadCalibrationFile(config.calibration_path);
  for (const CameraConfig& camera : config.cameras) {
    if (calibration.FindCamera(camera.id) < 0) {
      throw InputError(
          config.path, "line " + std::to_string(camera.line),
          "camera '" + camera.id + "' is not in the calibration " + config.calibration_path,
          "use the calibration's camera ids, or leave 'calibration' out");
    }
  }
  return CalibrationToYaml(calibration);
}

// The writer thread's loop: frames from the assembler to the file, buffers
// back to their streams, a flush every interval.
class WriterLoop {
 public:
  WriterLoop(FramesWriter* writer, FrameAssembler* assembler,
             const std::vector<std::unique_ptr<CameraDevice>>* devices, double flush_interval_s,
             const FramesWriterOptions& options)
      : writer_(writer),
        assembler_(assembler),
        devices_(devices),
        flush_interval_(std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(flush_interval_s))),
        sparse_threshold_(options.sparse_threshold),
        frames_(devices->size()),
        missing_(devices->size(), 0),
        first_missing_(devices->size(), -1) {
    if (options.compression == FrameCompression::kLz4) {
      for (const auto& device : *devices) encoders_.emplace_back(device->payload_bytes());
    }
  }

  void Run() {
    const double cpu_start = ThreadCpuSeconds();
    try {
      auto last_flush = Clock::now();
      while (const AssembledFrame* frame = assembler_->TakeOldest()) {
        double bytes = 0;
        for (size_t c = 0; c < frames_.size(); ++c) {
          const CameraSlot& slot = frame->cameras[c];
          CameraFrame& out = frames_[c];
          out.device_timestamp_ns = slot.device_timestamp_ns;
          out.host_timestamp_ns = slot.host_timestamp_ns;
          if (slot.buffer != nullptr) {
            size_t size = 0;
            void* pixels = const_cast<void*>(arv_buffer_get_data(slot.buffer, &size));
            const CameraDevice& device = *(*devices_)[c];
            // The buffer is ours until it goes back to its stream: zeroed in place.
            ZeroPixelsBelow(pixels, device.payload_bytes() / (device.bit_depth() <= 8 ? 1 : 2),
                            device.bit_depth() <= 8 ? 1 : 2, sparse_threshold_);
            if (!encoders_.empty()) {
              out.chunk =
                  encoders_[c].Encode(pixels, device.payload_bytes(), &out.chunk_filter_mask);
            }
            out.pixels = pixels;
            out.status = FrameStatus::kOk;
            bytes += static_cast<double>(device.payload_bytes());
          } else {
            out.pixels = nullptr;
            out.chunk = {};
            out.status = FrameStatus::kMissing;
            if (missing_[c]++ == 0) first_missing_[c] = frame->index;
          }
        }
        writer_->WriteFrame(frame->index, frames_);
        for (size_t c = 0; c < frames_.size(); ++c) {
          if (frame->cameras[c].buffer != nullptr) {
            (*devices_)[c]->PushBuffer(frame->cameras[c].buffer);
          }
        }
        assembler_->ReleaseOldest();
        bytes_.store(bytes_.load() + bytes);
        written_.fetch_add(1);
        if (Clock::now() - last_flush >= flush_interval_) {
          writer_->Flush();
          flushed_.store(written_.load());
          MC_LOG(kDebug) << "flushed " << flushed_.load() << " frames";
          last_flush = Clock::now();
        }
      }
    } catch (...) {
      error_ = std::current_exception();
      failed_.store(true);
      // Give back what the writer held; the captures now see every frame refused.
      assembler_->Finish(0);
    }
    cpu_s_.store(ThreadCpuSeconds() - cpu_start);
    done_.store(true);
  }

  bool failed() const { return failed_.load(); }
  bool done() const { return done_.load(); }
  std::exception_ptr error() const { return error_; }
  int64_t written() const { return written_.load(); }
  int64_t flushed() const { return flushed_.load(); }
  double bytes() const { return bytes_.load(); }
  double cpu_s() const { return cpu_s_.load(); }
  int64_t missing(int camera) const { return missing_[camera]; }
  int64_t first_missing(int camera) const { return first_missing_[camera]; }

 private:
  FramesWriter* writer_;
  FrameAssembler* assembler_;
  const std::vector<std::unique_ptr<CameraDevice>>* devices_;
  Clock::duration flush_interval_;
  int sparse_threshold_;
  std::vector<h5::Lz4ChunkEncoder> encoders_;  // per camera, with --compression lz4
  std::vector<CameraFrame> frames_;
  std::vector<int64_t> missing_, first_missing_;
  std::atomic<int64_t> written_{0}, flushed_{0};
  std::atomic<double> bytes_{0}, cpu_s_{0};
  std::atomic<bool> failed_{false}, done_{false};
  std::exception_ptr error_;
};

std::string StatusLine(const std::vector<std::unique_ptr<CameraCapture>>& captures,
                       std::vector<int64_t>* last_images, double dt,
                       const FrameAssembler& assembler, const WriterLoop& writer,
                       double* last_bytes) {
  std::ostringstream line;
  line.precision(3);
  for (size_t c = 0; c < captures.size(); ++c) {
    const CaptureCounters& counters = captures[c]->counters();
    const int64_t images = counters.images.load();
    line << captures[c]->id() << " " << std::lround((images - (*last_images)[c]) / dt) << " fps";
    const int64_t dropped = writer.missing(static_cast<int>(c));
    if (dropped > 0) line << " (" << dropped << " missing)";
    if (counters.lost.load()) line << " LOST";
    line << ", ";
    (*last_images)[c] = images;
  }
  line << "queue " << assembler.Depth() << ", " << (writer.bytes() - *last_bytes) / dt / 1e6
       << " MB/s, " << writer.written() << " frames";
  *last_bytes = writer.bytes();
  return line.str();
}

}  // namespace

void RequestRecordStop(int signal_number) { g_stop_signal.store(signal_number); }

void RecordOptions::Validate() const {
  constexpr const char* kName = "RecordOptions";
  Require(!config_path.empty(), kName, "config_path", "is empty: give --config");
  Require(!output_path.empty(), kName, "output_path", "is empty: give -o/--output");
  Require(frames >= 0, kName, "frames", "must be >= 0 (--frame-count)");
  Require(duration_s >= 0 && std::isfinite(duration_s), kName, "duration_s",
          "must be >= 0 (--duration-s)");
  Require(flush_interval_s > 0, kName, "flush_interval_s", "must be > 0 (--flush-interval-s)");
  Require(camera_timeout_s > 0, kName, "camera_timeout_s", "must be > 0 (--camera-timeout-s)");
  writer.Validate();
}

bool RecordSummary::AnyMissing() const {
  for (const CameraRecordSummary& camera : cameras) {
    if (camera.missing > 0) return true;
  }
  return false;
}

std::string RecordSummary::Report() const {
  std::ostringstream out;
  out.precision(3);
  const double camera_frames = static_cast<double>(frames) * cameras.size();
  out << output_path << ": " << frames << " frames from " << cameras.size() << " cameras in "
      << seconds << " s (" << stop_reason << "), " << bytes_written / 1e6 << " MB of images, "
      << (seconds > 0 ? bytes_written / 1e6 / seconds : 0) << " MB/s; recorder CPU "
      << recorder_cpu_s << " s";
  if (camera_frames > 0) {
    out << " (" << recorder_cpu_s / camera_frames * 1e3 << " ms per camera-frame); writer "
        << writer_cpu_s / camera_frames * 1e3 << " ms per camera-frame";
  }
  if (file_bytes > 0 && bytes_written > 0) {
    out << "; file " << file_bytes / 1e6 << " MB (" << bytes_written / file_bytes
        << "x smaller than the images)";
  }
  for (const CameraRecordSummary& camera : cameras) {
    out << "\n  " << camera.id << " (" << camera.device_id << "): " << camera.recorded << " of "
        << frames << " frames";
    if (camera.missing > 0) {
      out << ", " << camera.missing << " MISSING (the first is frame " << camera.first_missing
          << ")";
      if (camera.incomplete > 0) out << " (" << camera.incomplete << " incomplete)";
    }
    if (camera.late > 0) out << ", " << camera.late << " late images dropped";
    if (camera.skipped_triggers > 0) out << ", " << camera.skipped_triggers << " triggers skipped";
    if (camera.resynced > 0) out << ", " << camera.resynced << " images placed by arrival time";
    if (camera.lost) {
      out << ", LOST from frame " << camera.lost_at << ": " << camera.lost_reason;
    }
  }
  if (forced_frames > 0)
    out << "\n  " << forced_frames << " frames written before a lagging camera";
  return out.str();
}

std::string ListCamerasTable() {
  std::string table = "id\tvendor\tmodel\tserial\taddress\tprotocol\n" + DeviceTable(ListDevices());
  arv_shutdown();
  return table;
}

// Releases Aravis's global state (interfaces, discovery) when a recording
// ends, normally or by an exception, after every camera object is gone.
struct AravisSession {
  ~AravisSession() { arv_shutdown(); }
};

RecordSummary RunRecord(const RecordOptions& options) {
  options.Validate();
  AravisSession aravis;
  const RecordConfig config = ReadRecordConfig(options.config_path);
  FramesWriterOptions writer_options = options.writer;
  if (!options.compression_given && config.compression) {
    writer_options.compression = *config.compression;
  }
  if (!options.sparse_given && config.sparse_threshold) {
    writer_options.sparse_threshold = *config.sparse_threshold;
  }
  TrialInfo trial;
  trial.frame_rate_hz = config.frame_rate_hz;
  trial.calibration_yaml = CalibrationText(config);
  const Provenance provenance = StageProvenance("mc-record", options.command_line,
                                                {options.config_path, config.calibration_path}, {});

  // SIGINT/SIGTERM go to this thread only (unblocked below, after every
  // thread is started): a signal must never interrupt Aravis's socket I/O
  // or a capture thread in the middle of a trigger.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  struct Unblock {
    sigset_t* set;
    ~Unblock() { pthread_sigmask(SIG_UNBLOCK, set, nullptr); }
  } unblock{&stop_signals};

  // Open every camera before the output exists: a wrong id fails fast.
  const std::vector<DeviceInfo> devices = ListDevices();
  const int buffers = config.EffectiveBuffers();
  std::vector<std::unique_ptr<CameraDevice>> cameras;
  std::vector<FrameCameraInfo> infos;
  for (const CameraConfig& camera : config.cameras) {
    cameras.push_back(std::make_unique<CameraDevice>(config, camera, devices, buffers));
    infos.push_back({camera.id, cameras.back()->width(), cameras.back()->height(),
                     cameras.back()->bit_depth()});
  }
  FramesWriter writer =
      FramesWriter::Create(options.output_path, infos, trial, provenance, writer_options);

  // The ring holds at most the images the streams can lend at once, less a
  // few that Aravis is filling.
  FrameAssembler assembler(static_cast<int>(cameras.size()), std::max(4, buffers - 3));
  WriterLoop writer_loop(&writer, &assembler, &cameras, options.flush_interval_s, writer_options);
  std::atomic<bool> stop{false};
  CaptureSchedule schedule;
  schedule.trigger = config.trigger;
  schedule.frame_rate_hz = config.frame_rate_hz;
  schedule.frames = options.frames;
  schedule.camera_timeout_s = options.camera_timeout_s;
  for (auto& camera : cameras) camera->StartAcquisition();
  // The first trigger once every capture thread is up and every camera is
  // armed: cameras need some time after AcquisitionStart (Aravis's fake
  // camera looks at its acquisition state only every 100 ms while idle; with
  // 50 ms here its first two triggers merged into one image).
  schedule.start = Clock::now() + std::chrono::milliseconds(250);
  const double cpu_start = ProcessCpuSeconds();
  std::vector<std::unique_ptr<CameraCapture>> captures;
  for (size_t c = 0; c < cameras.size(); ++c) {
    captures.push_back(std::make_unique<CameraCapture>(
        static_cast<int>(c), config.cameras[c].id, cameras[c].get(), &assembler, schedule, &stop));
  }
  std::thread writer_thread([&] {
    pthread_setname_np(pthread_self(), "writer");
    writer_loop.Run();
  });
  for (auto& capture : captures) capture->Start();
  pthread_sigmask(SIG_UNBLOCK, &stop_signals, nullptr);

  RecordSummary summary;
  summary.output_path = options.output_path;
  summary.stop_reason = options.frames > 0 ? "--frame-count reached" : "--duration-s reached";
  const bool draw_status = isatty(STDERR_FILENO) && LogEnabled(LogLevel::kInfo);
  std::vector<int64_t> last_images(captures.size(), 0);
  double last_bytes = 0;
  auto last_status = Clock::now();
  while (true) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    bool all_done = true;
    for (auto& capture : captures) all_done &= capture->finished();
    if (all_done) break;
    if (!stop.load()) {
      if (const int signal_number = g_stop_signal.load()) {
        summary.stop_reason = signal_number == SIGINT ? "stopped by SIGINT" : "stopped by SIGTERM";
        stop.store(true);
      } else if (options.duration_s > 0 &&
                 Seconds(Clock::now() - schedule.start) >= options.duration_s) {
        stop.store(true);
      } else if (writer_loop.failed()) {
        summary.stop_reason = "write failed";
        stop.store(true);
      }
    }
    const double dt = Seconds(Clock::now() - last_status);
    if (dt >= options.status_interval_s) {
      const std::string line =
          StatusLine(captures, &last_images, dt, assembler, writer_loop, &last_bytes);
      if (draw_status) {
        std::fprintf(stderr, "\r\033[K%s", line.c_str());
      } else {
        MC_LOG(kDebug) << line;
      }
      last_status = Clock::now();
    }
  }
  if (draw_status) std::fprintf(stderr, "\r\033[K");
  for (auto& capture : captures) capture->Join();
  // The file ends where every camera still running was triggered: a stop
  // request reaches the cameras' threads at slightly different triggers.
  int64_t end = options.frames;
  if (end == 0 || stop.load()) {
    int64_t live = std::numeric_limits<int64_t>::max(), any = 0;
    for (auto& capture : captures) {
      any = std::max(any, capture->triggers_fired());
      if (!capture->counters().lost.load()) live = std::min(live, capture->triggers_fired());
    }
    end = live != std::numeric_limits<int64_t>::max() ? live : any;
    if (options.frames > 0) end = std::min(end, options.frames);
  }
  assembler.Finish(end);
  writer_thread.join();
  assembler.ReturnUnwritten(
      [&](int camera, ArvBuffer* buffer) { cameras[camera]->PushBuffer(buffer); });
  for (auto& camera : cameras) camera->StopAcquisition();
  summary.seconds = Seconds(Clock::now() - schedule.start);
  summary.recorder_cpu_s = ProcessCpuSeconds() - cpu_start;

  if (writer_loop.failed()) {
    const std::string leftover = writer.Keep();
    try {
      std::rethrow_exception(writer_loop.error());
    } catch (const InputError& error) {
      throw InputError(options.output_path, "frame " + std::to_string(writer_loop.written()),
                       "writing failed: " + error.problem() + ". The " +
                           std::to_string(writer_loop.flushed()) +
                           " frames up to the last flush are in " + leftover,
                       "free space (or raise the file size limit), then read the leftover as it "
                       "is or make it a regular file with mc-record --recover " +
                           leftover + " -o " + options.output_path);
    }
  }
  writer.Close();
  summary.writer_cpu_s = writer_loop.cpu_s();
  std::error_code size_error;
  const auto file_bytes = std::filesystem::file_size(options.output_path, size_error);
  if (!size_error) summary.file_bytes = static_cast<double>(file_bytes);
  summary.frames = writer_loop.written();
  summary.bytes_written = writer_loop.bytes();
  summary.forced_frames = assembler.forced();
  for (size_t c = 0; c < captures.size(); ++c) {
    const CaptureCounters& counters = captures[c]->counters();
    CameraRecordSummary camera;
    camera.id = config.cameras[c].id;
    camera.device_id = cameras[c]->device_id();
    camera.missing = writer_loop.missing(static_cast<int>(c));
    camera.first_missing = writer_loop.first_missing(static_cast<int>(c));
    camera.recorded = summary.frames - camera.missing;
    camera.incomplete = counters.incomplete.load();
    camera.late = counters.refused.load();
    camera.skipped_triggers = counters.skipped_triggers.load();
    camera.resynced = counters.resynced.load();
    camera.lost = counters.lost.load();
    camera.lost_reason = captures[c]->lost_reason();
    camera.lost_at = captures[c]->lost_at();
    summary.cameras.push_back(camera);
  }
  return summary;
}

}  // namespace mc
