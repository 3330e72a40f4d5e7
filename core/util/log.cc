#include "core/util/log.h"

#include <unistd.h>

#include <atomic>

#include "core/util/progress.h"

namespace mc {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::kInfo)};

const char* Prefix(LogLevel level) {
  switch (level) {
    case LogLevel::kError:
      return "error: ";
    case LogLevel::kWarning:
      return "warning: ";
    case LogLevel::kInfo:
      return "";
    case LogLevel::kDebug:
      return "debug: ";
  }
  return "";
}
}  // namespace

void SetLogLevel(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel GetLogLevel() { return static_cast<LogLevel>(g_level.load()); }
bool LogEnabled(LogLevel level) { return static_cast<int>(level) <= g_level.load(); }

namespace internal {
LogLine::~LogLine() {
  std::string line = Prefix(level_) + stream_.str() + "\n";
  ClearProgressLine();
  ssize_t unused = ::write(STDERR_FILENO, line.data(), line.size());
  (void)unused;
}
}  // namespace internal

}  // namespace mc
