#include "core/util/progress.h"

#include <unistd.h>

#include <cstdio>

#include "core/util/log.h"

namespace mc {
namespace {
std::atomic<bool> g_line_drawn{false};
}

void ClearProgressLine() {
  if (g_line_drawn.exchange(false)) {
    const char kClear[] = "\r\033[K";
    ssize_t unused = ::write(STDERR_FILENO, kClear, sizeof(kClear) - 1);
    (void)unused;
  }
}

bool Progress::Enabled() { return ::isatty(STDERR_FILENO) && LogEnabled(LogLevel::kInfo); }

Progress::Progress(std::string label, int64_t total)
    : label_(std::move(label)),
      total_(total),
      enabled_(Enabled()),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { Finish(); }

void Progress::Advance(int64_t count) {
  int64_t done = done_.fetch_add(count) + count;
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  // Redraw at most 10 times a second; skip when another thread is drawing.
  std::unique_lock lock(draw_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  Draw(done);
}

void Progress::Draw(int64_t done) {
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  char line[256];
  int n =
      std::snprintf(line, sizeof(line), "\r\033[K%s: %lld/%lld (%.0f%%) %.1f/s", label_.c_str(),
                    static_cast<long long>(done), static_cast<long long>(total_),
                    total_ > 0 ? 100.0 * done / total_ : 0.0, seconds > 0 ? done / seconds : 0.0);
  if (n > 0) {
    ssize_t unused = ::write(STDERR_FILENO, line, std::min<size_t>(n, sizeof(line) - 1));
    (void)unused;
    g_line_drawn = true;
  }
}

void Progress::Finish() {
  if (finished_) return;
  finished_ = true;
  if (enabled_) ClearProgressLine();
}

}  // namespace mc
