#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace mc {

// A one-line progress display on stderr, drawn only when stderr is a terminal
// and the log level is at least kInfo; otherwise it draws nothing. Thread-safe:
// workers call Advance() concurrently.
class Progress {
 public:
  Progress(std::string label, int64_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void Advance(int64_t count = 1);
  // Clears the line; called by the destructor.
  void Finish();

  static bool Enabled();

 private:
  void Draw(int64_t done);

  std::string label_;
  int64_t total_;
  std::atomic<int64_t> done_{0};
  bool enabled_;
  bool finished_ = false;
  std::mutex draw_mutex_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

// Erases a progress line in flight before a log line is written.
void ClearProgressLine();

}  // namespace mc
