#include "core/util/std_streams.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "core/util/error.h"

namespace mc {
namespace {

std::vector<uint8_t>& StdinCache() {
  static std::vector<uint8_t> bytes;
  return bytes;
}
bool g_stdin_read = false;

std::string MiB(size_t bytes) { return std::to_string(bytes >> 20) + " MiB"; }

}  // namespace

size_t StdinLimitBytes() {
  if (const char* text = std::getenv("MC_STDIN_LIMIT_MB")) {
    char* end = nullptr;
    unsigned long long mb = std::strtoull(text, &end, 10);
    if (end != text && *end == '\0' && mb > 0) return static_cast<size_t>(mb) << 20;
  }
  return size_t{4096} << 20;
}

std::span<const uint8_t> StdinBytes() {
  std::vector<uint8_t>& bytes = StdinCache();
  if (g_stdin_read) return bytes;
  if (::isatty(STDIN_FILENO)) {
    throw UsageError(
        "the input '-' means stdin, which is a terminal here: pipe a stage file in (e.g. "
        "'mc-centroid t.frames.h5 -o - | mc-triangulate - -o t.points.h5') or give a path");
  }
  const size_t limit = StdinLimitBytes();
  size_t size = 0;
  bytes.resize(size_t{1} << 20);
  for (;;) {
    if (size == bytes.size()) {
      if (size >= limit) {
        bytes.clear();
        bytes.shrink_to_fit();
        throw InputError("stdin", "",
                         "more than " + MiB(limit) +
                             " arrived; '-' holds the whole input in memory and is meant for "
                             "the compact stage files (centroids onward)",
                         "give the file's path instead of '-' (a frames file especially), or "
                         "raise the limit with MC_STDIN_LIMIT_MB");
      }
      bytes.resize(std::min(limit, 2 * bytes.size()));
    }
    ssize_t n = ::read(STDIN_FILENO, bytes.data() + size, bytes.size() - size);
    if (n < 0) {
      if (errno == EINTR) continue;
      int error = errno;
      throw InputError("stdin", "", std::string("cannot read: ") + std::strerror(error),
                       "pipe a stage file in or give a path");
    }
    if (n == 0) break;
    size += static_cast<size_t>(n);
  }
  bytes.resize(size);
  g_stdin_read = true;
  if (bytes.empty()) {
    throw InputError("stdin", "",
                     "empty input: nothing arrived through the pipe (the stage before this "
                     "one failed or wrote nothing; its message is above)",
                     "fix the failing stage; run pipelines with 'set -o pipefail' to see the "
                     "first failure in the exit status");
  }
  return bytes;
}

void RequireStdoutIsNotTerminal() {
  if (::isatty(STDOUT_FILENO)) {
    throw UsageError(
        "the output '-' means stdout, which is a terminal here: binary data are not written "
        "to a terminal; pipe it to the next stage (e.g. '-o - | mc-solve - -o t.pose.h5') or "
        "give a path");
  }
}

void WriteToStdout(std::span<const uint8_t> bytes) {
  // A closed pipe is an error to report, not a silent death by SIGPIPE.
  ::signal(SIGPIPE, SIG_IGN);
  size_t done = 0;
  while (done < bytes.size()) {
    ssize_t n = ::write(STDOUT_FILENO, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      int error = errno;
      throw InputError("stdout", "", std::string("cannot write: ") + std::strerror(error),
                       error == EPIPE ? "the next stage of the pipeline stopped reading (it "
                                        "failed?); see its message"
                                      : "check where stdout goes (free space, permissions)");
    }
    done += static_cast<size_t>(n);
  }
}

void CopyFileToStdout(const std::string& path) {
  int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) {
    int error = errno;
    throw InputError(path, "", std::string("cannot reopen the output: ") + std::strerror(error),
                     "check the temporary directory ($TMPDIR)");
  }
  std::vector<uint8_t> block(size_t{1} << 20);
  for (;;) {
    ssize_t n = ::read(fd, block.data(), block.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      int error = errno;
      ::close(fd);
      if (n < 0) {
        throw InputError(path, "",
                         std::string("cannot read the output back: ") + std::strerror(error));
      }
      return;
    }
    try {
      WriteToStdout(std::span<const uint8_t>(block.data(), static_cast<size_t>(n)));
    } catch (...) {
      ::close(fd);
      throw;
    }
  }
}

}  // namespace mc
