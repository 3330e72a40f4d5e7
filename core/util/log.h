#pragma once

#include <sstream>
#include <string>

namespace mc {

// Logs go to stderr only; stdout carries data.
enum class LogLevel { kError = 0, kWarning = 1, kInfo = 2, kDebug = 3 };

// Default kInfo; `-q` sets kWarning, `-v` kDebug.
void SetLogLevel(LogLevel level);
LogLevel GetLogLevel();
bool LogEnabled(LogLevel level);

namespace internal {
// Writes one whole line on destruction (one write call, so lines of parallel
// threads do not interleave).
class LogLine {
 public:
  explicit LogLine(LogLevel level) : level_(level) {}
  ~LogLine();
  template <typename T>
  LogLine& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }

 private:
  LogLevel level_;
  std::ostringstream stream_;
};
}  // namespace internal

}  // namespace mc

// MC_LOG(kInfo) << "wrote " << n << " frames";
#define MC_LOG(level)                             \
  if (!::mc::LogEnabled(::mc::LogLevel::level)) { \
  } else                                          \
    ::mc::internal::LogLine(::mc::LogLevel::level)
