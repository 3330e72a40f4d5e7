#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

namespace mc::test {

// Built with the sanitizers (scripts/test --sanitize): heavy accuracy tests
// run a reduced form there and the full one in the Release build.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

// The project's source tree (for models/ and scripts/).
std::filesystem::path SourceDir();

// ../shared/data beside the checkout, or empty when it is absent.
std::filesystem::path SharedDataDir();

// A fresh empty directory under the system temp dir, removed with the object.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// MC_SHARED_DATA_REQUIRED=1 in the environment: a test whose shared data is
// missing fails instead of skipping (MC_REQUIRE_SHARED_DATA).
bool SharedDataRequired();

// Writes `text` to `path` (overwriting).
void WriteTextFile(const std::string& path, const std::string& text);
// The whole file (empty when it cannot be read).
std::string ReadTextFile(const std::string& path);

// models/<name> in the source tree ("human41.yaml", "studio10.yaml").
std::string Models(const std::string& name);

// The number after "key": in a JSON text (mc-eval --json, the calibration
// reports); -1 when the key is absent.
double JsonValue(const std::string& json, const std::string& key);

// The path of a built tool (bin/mc-synth, ...).
std::string ToolPath(const std::string& name);

// Runs a shell command; returns its exit status and fills stdout/stderr.
struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
CommandResult RunCommand(const std::string& command);

}  // namespace mc::test

// Skips the current test with a clear message when ../shared/data is absent;
// fails it instead when MC_SHARED_DATA_REQUIRED=1 (.ci/run sets it), so that
// CI can never pass by skipping the tests on real data.
#define MC_REQUIRE_SHARED_DATA(relative_path)                                                  \
  std::filesystem::path shared_path = ::mc::test::SharedDataDir();                             \
  if (shared_path.empty() || !std::filesystem::exists(shared_path / (relative_path))) {        \
    if (::mc::test::SharedDataRequired()) {                                                    \
      FAIL() << "../shared/data/" << (relative_path)                                           \
             << " is absent and MC_SHARED_DATA_REQUIRED is set: this run must test real data"; \
    }                                                                                          \
    GTEST_SKIP() << "../shared/data/" << (relative_path)                                       \
                 << " is absent: this test needs the shared real data beside the checkout";    \
  }                                                                                            \
  shared_path /= (relative_path)
