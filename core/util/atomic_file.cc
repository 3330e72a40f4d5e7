#include "core/util/atomic_file.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>

#include "core/util/error.h"
#include "core/util/std_streams.h"

namespace mc {
namespace {

// Temporaries alive now, kept in fixed storage so that the signal handler can
// unlink them without allocating (unlink is async-signal-safe).
constexpr int kMaxTemporaries = 64;
constexpr int kMaxPath = 4096;
char g_temp_paths[kMaxTemporaries][kMaxPath];
std::atomic<bool> g_slot_used[kMaxTemporaries];
std::once_flag g_handlers_installed;

void RemoveTemporariesAndReraise(int signal_number) {
  for (int i = 0; i < kMaxTemporaries; ++i) {
    if (g_slot_used[i].load()) ::unlink(g_temp_paths[i]);
  }
  ::signal(signal_number, SIG_DFL);
  ::raise(signal_number);
}

void InstallHandlers() {
  // SIGABRT too: a failed MC_CHECK must not leave a half-written file either.
  for (int signal_number : {SIGINT, SIGTERM, SIGHUP, SIGABRT}) {
    struct sigaction previous {};
    ::sigaction(signal_number, nullptr, &previous);
    // Leave alone a handler that the program set itself (e.g. mc-record's).
    if (previous.sa_handler != SIG_DFL) continue;
    struct sigaction action {};
    action.sa_handler = RemoveTemporariesAndReraise;
    sigemptyset(&action.sa_mask);
    ::sigaction(signal_number, &action, nullptr);
  }
}

int Register(const std::string& path) {
  std::call_once(g_handlers_installed, InstallHandlers);
  if (path.size() + 1 > kMaxPath) return -1;
  for (int i = 0; i < kMaxTemporaries; ++i) {
    bool expected = false;
    if (g_slot_used[i].compare_exchange_strong(expected, true)) {
      // Mark used first, then fill: a signal in between unlinks a stale name,
      // which is harmless (unlink of a missing file fails quietly).
      std::memcpy(g_temp_paths[i], path.c_str(), path.size() + 1);
      return i;
    }
  }
  return -1;
}

void Unregister(int slot) {
  if (slot >= 0) g_slot_used[slot] = false;
}

std::string TempPathFor(const std::string& target) {
  std::filesystem::path p(target);
  std::string name = "." + p.filename().string() + ".tmp-" + std::to_string(::getpid());
  return (p.parent_path() / name).string();
}

// For "-" (stdout): a private temporary under $TMPDIR, copied out on Commit.
std::string MakeStdoutTemporary() {
  const char* dir = std::getenv("TMPDIR");
  std::string pattern = std::string(dir && *dir ? dir : "/tmp") + "/mc-stdout-XXXXXX";
  int fd = ::mkstemp(pattern.data());
  if (fd < 0) {
    int error = errno;
    throw InputError("stdout", "",
                     std::string("cannot create a temporary file for it: ") + std::strerror(error),
                     "set TMPDIR to a writable directory");
  }
  ::close(fd);
  return pattern;
}

}  // namespace

AtomicOutputFile::AtomicOutputFile(std::string target_path) : target_path_(std::move(target_path)) {
  if (IsStdStreamPath(target_path_)) {
    RequireStdoutIsNotTerminal();
    temp_path_ = MakeStdoutTemporary();
    registry_slot_ = Register(temp_path_);
    return;
  }
  temp_path_ = TempPathFor(target_path_);
  std::error_code ec;
  std::filesystem::path parent = std::filesystem::path(target_path_).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec)) {
    throw InputError(target_path_, "",
                     "the output directory '" + parent.string() + "' does not exist",
                     "create it first or choose another output path");
  }
  registry_slot_ = Register(temp_path_);
}

AtomicOutputFile::~AtomicOutputFile() {
  if (!done_) Abandon();
}

void AtomicOutputFile::Commit() {
  MC_CHECK(!done_) << "Commit after Commit/Abandon of " << target_path_;
  if (IsStdStreamPath(target_path_)) {
    CopyFileToStdout(temp_path_);  // on failure the destructor removes the temporary
    Abandon();
    return;
  }
  if (std::rename(temp_path_.c_str(), target_path_.c_str()) != 0) {
    int error = errno;
    Abandon();
    throw InputError(target_path_, "",
                     std::string("cannot write the output: ") + std::strerror(error),
                     "check the directory's permissions and free space");
  }
  done_ = true;
  Unregister(registry_slot_);
}

void AtomicOutputFile::Abandon() {
  if (done_) return;
  done_ = true;
  ::unlink(temp_path_.c_str());
  Unregister(registry_slot_);
}

}  // namespace mc
