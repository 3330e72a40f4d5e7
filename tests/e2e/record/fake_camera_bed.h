#pragma once

// The test bed of mc-record: loopback addresses added for a test and removed
// afterwards, mc-fake-cameras processes started and stopped by pid, a small
// mc-synth studio (4 cameras of studio10 at 512 x 512) whose rendered frames
// the fake cameras serve.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "formats/calibration/calibration_file.h"
#include "formats/stage/frames_file.h"
#include "tests/support/test_support.h"

extern char** environ;

namespace mc::test {

inline std::string ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Whether this process may add loopback addresses (root and `ip` present).
inline bool CanAddLoopbackAddresses() {
  return geteuid() == 0 && RunCommand("ip -V").exit_code == 0;
}

// 127.0.0.<first> ... <first + count - 1> on lo for the object's lifetime.
class LoopbackAddresses {
 public:
  LoopbackAddresses(int first, int count) {
    for (int i = 0; i < count; ++i) {
      const std::string address = "127.0.0." + std::to_string(first + i);
      RunCommand("ip addr del " + address + "/32 dev lo");  // a leftover of a killed test
      const CommandResult added = RunCommand("ip addr add " + address + "/32 dev lo");
      EXPECT_EQ(added.exit_code, 0) << added.err;
      addresses_.push_back(address);
    }
  }
  ~LoopbackAddresses() {
    for (const std::string& address : addresses_)
      RunCommand("ip addr del " + address + "/32 dev lo");
  }
  const std::vector<std::string>& addresses() const { return addresses_; }

 private:
  std::vector<std::string> addresses_;
};

// A child process with stdout and stderr in files; SIGTERM then SIGKILL on
// destruction if it still runs.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, const std::string& out_path,
               const std::string& err_path)
      : out_path_(out_path), err_path_(err_path) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    std::vector<char*> args;
    for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
    args.push_back(nullptr);
    const int result = posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    EXPECT_EQ(result, 0) << "cannot start " << argv[0];
    if (result != 0) pid_ = -1;
  }
  ~ChildProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGTERM);
      for (int i = 0; i < 100 && !Exited(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (!exited_) {
        kill(pid_, SIGKILL);
        Wait();
      }
    }
  }
  pid_t pid() const { return pid_; }
  void Signal(int signal_number) { kill(pid_, signal_number); }
  // True once the child ended (status() then holds its wait status).
  bool Exited() {
    if (exited_) return true;
    if (waitpid(pid_, &status_, WNOHANG) == pid_) exited_ = true;
    return exited_;
  }
  // Waits for the end; the exit code, or 128 + the signal.
  int Wait() {
    if (!exited_) {
      waitpid(pid_, &status_, 0);
      exited_ = true;
    }
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  }
  std::string out() const { return ReadWholeFile(out_path_); }
  std::string err() const { return ReadWholeFile(err_path_); }
  // Polls until `predicate(out, err)` holds or `timeout_s` passes.
  template <typename Predicate>
  bool WaitFor(Predicate predicate, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() +
                     std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
    while (std::chrono::steady_clock::now() < end) {
      if (predicate(out(), err())) return true;
      if (Exited()) return predicate(out(), err());
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

 private:
  std::string out_path_, err_path_;
  pid_t pid_ = -1;
  int status_ = 0;
  bool exited_ = false;
};

inline int CountLines(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

// A 4-camera studio: cameras 1, 3, 6 and 8 of studio10 at half resolution,
// renamed cam01 to cam04.
inline void WriteSmallRig(const std::string& path) {
  Calibration rig = ReadCalibrationFile((SourceDir() / "models" / "studio10.yaml").string());
  std::vector<Camera> kept;
  for (int index : {0, 2, 5, 7}) {
    Camera camera = rig.cameras[index];
    camera.id = "cam0" + std::to_string(kept.size() + 1);
    camera.serial = "GV" + std::to_string(kept.size() + 1);
    camera.width /= 2;
    camera.height /= 2;
    camera.intrinsics.fx /= 2;
    camera.intrinsics.fy /= 2;
    camera.intrinsics.cx = (camera.intrinsics.cx + 0.5) / 2 - 0.5;
    camera.intrinsics.cy = (camera.intrinsics.cy + 0.5) / 2 - 0.5;
    kept.push_back(camera);
  }
  rig.cameras = kept;
  WriteCalibrationFile(path, rig);
}

// The value of "key": NUMBER in mc-eval's one-line JSON, NaN when absent.
inline double JsonNumber(const std::string& json, const std::string& key) {
  const size_t at = json.find("\"" + key + "\":");
  if (at == std::string::npos) return std::nan("");
  return std::strtod(json.c_str() + at + key.size() + 3, nullptr);
}

// mc.record YAML naming each camera by address.
inline std::string RecordConfigYaml(const std::vector<std::string>& ids,
                                    const std::vector<std::string>& addresses,
                                    const std::string& calibration_path, double rate_hz) {
  std::string yaml =
      "format: mc.record\nformat_version: 1\nframe_rate_hz: " + std::to_string(rate_hz) +
      "\ntrigger: software\n";
  if (!calibration_path.empty()) yaml += "calibration: " + calibration_path + "\n";
  yaml += "camera_defaults: {packet_size: 8192, pixel_format: Mono8}\ncameras:\n";
  for (size_t i = 0; i < ids.size(); ++i) {
    yaml += "  - id: " + ids[i] + "\n    address: " + addresses[i] + "\n";
  }
  return yaml;
}

}  // namespace mc::test
