#pragma once

#include <string>

namespace mc {

// An output file that appears under its final name only when complete.
//
// The writer writes to temp_path() (a hidden name beside the target, so the
// final rename stays on one file system); Commit() renames it to the target.
// Destroying an uncommitted AtomicOutputFile removes the temporary, and so does
// SIGINT/SIGTERM/SIGHUP/SIGABRT while it is alive: a failed or interrupted stage never
// leaves a half-written file under the final name.
//
// The target "-" is stdout: the temporary is then a private file under
// $TMPDIR, and Commit() copies it to stdout, so that a failed stage writes
// nothing there (the constructor refuses a terminal with UsageError).
class AtomicOutputFile {
 public:
  explicit AtomicOutputFile(std::string target_path);
  ~AtomicOutputFile();
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;

  const std::string& target_path() const { return target_path_; }
  const std::string& temp_path() const { return temp_path_; }

  // Renames the temporary to the target (replacing an older target). Throws
  // InputError when the rename fails.
  void Commit();
  // Removes the temporary without committing.
  void Abandon();

 private:
  std::string target_path_;
  std::string temp_path_;
  int registry_slot_ = -1;
  bool done_ = false;
};

}  // namespace mc
