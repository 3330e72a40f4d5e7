#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "core/util/atomic_file.h"
#include "core/util/error.h"
#include "core/util/parallel.h"
#include "core/util/tool_main.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

TEST(InputError, MessageNamesFilePlaceProblemAndRemedy) {
  InputError error("model.yaml", "line 12", "unknown parent link 'torso'",
                   "define the link before using it as a parent");
  EXPECT_STREQ(error.what(),
               "model.yaml: line 12: unknown parent link 'torso'. Fix: define the link before "
               "using it as a parent");
  EXPECT_EQ(error.file(), "model.yaml");
  EXPECT_EQ(error.place(), "line 12");
}

TEST(InputError, OmitsEmptyParts) {
  EXPECT_STREQ(InputError("", "", "no input").what(), "no input");
}

TEST(CheckDeathTest, AbortsWithConditionAndMessage) {
  EXPECT_DEATH(MC_CHECK(1 + 1 == 3) << "arithmetic " << 42,
               "check failed: 1 \\+ 1 == 3: arithmetic 42");
}

TEST(AtomicOutputFile, AppearsOnlyAfterCommit) {
  test::TempDir dir;
  std::string target = dir.File("out.h5");
  {
    AtomicOutputFile file(target);
    test::WriteTextFile(file.temp_path(), "data");
    EXPECT_FALSE(std::filesystem::exists(target));
    EXPECT_EQ(std::filesystem::path(file.temp_path()).parent_path(), dir.path());
    file.Commit();
    EXPECT_FALSE(std::filesystem::exists(file.temp_path()));
  }
  EXPECT_TRUE(std::filesystem::exists(target));
}

TEST(AtomicOutputFile, UncommittedLeavesNothingAndKeepsOlderTarget) {
  test::TempDir dir;
  std::string target = dir.File("out.h5");
  test::WriteTextFile(target, "old");
  std::string temp;
  {
    AtomicOutputFile file(target);
    temp = file.temp_path();
    test::WriteTextFile(temp, "half");
  }
  EXPECT_FALSE(std::filesystem::exists(temp));
  EXPECT_EQ(std::filesystem::file_size(target), 3u);
}

TEST(AtomicOutputFile, MissingDirectoryIsAClearError) {
  try {
    AtomicOutputFile file("/nonexistent-dir-for-test/out.h5");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  }
}

TEST(AtomicOutputFileDeathTest, SignalRemovesTemporary) {
  test::TempDir dir;
  std::string target = dir.File("out.h5");
  std::string temp_name = "." + std::string("out.h5") + ".tmp-";
  EXPECT_EXIT(
      {
        AtomicOutputFile file(target);
        test::WriteTextFile(file.temp_path(), "half");
        raise(SIGTERM);
      },
      ::testing::KilledBySignal(SIGTERM), "");
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    ADD_FAILURE() << "left behind: " << entry.path();
  }
}

TEST(ParallelFor, VisitsEveryIndexOnceWithValidWorkers) {
  for (int threads : {1, 2, 7}) {
    std::vector<std::atomic<int>> visits(1000);
    std::atomic<bool> bad_worker{false};
    ParallelFor(
        0, 1000, threads,
        [&](int64_t i, int worker) {
          visits[i]++;
          if (worker < 0 || worker >= threads) bad_worker = true;
        },
        13);
    for (auto& v : visits) ASSERT_EQ(v.load(), 1);
    EXPECT_FALSE(bad_worker);
  }
}

TEST(ParallelFor, RethrowsTheBodysException) {
  EXPECT_THROW(ParallelFor(0, 100, 2,
                           [](int64_t i, int) {
                             if (i == 57) throw std::runtime_error("frame 57");
                           }),
               std::runtime_error);
}

TEST(CommandLineString, QuotesWhatTheShellWouldSplit) {
  const char* argv[] = {"mc-synth", "-o", "my trial.h5", "--name=it's"};
  EXPECT_EQ(CommandLineString(4, argv), "mc-synth -o 'my trial.h5' '--name=it'\\''s'");
  const char* empty[] = {"mc-label", ""};
  EXPECT_EQ(CommandLineString(2, empty), "mc-label ''");
}

int RunWith(std::vector<std::string> args, const std::function<void()>& body) {
  CLI::App app("test tool", "mc-test");
  CommonOptions options;
  AddCommonOptions(app, &options);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return RunTool(app, static_cast<int>(argv.size()), argv.data(), &options, body);
}

TEST(RunTool, MapsOutcomesToExitCodes) {
  EXPECT_EQ(RunWith({"mc-test"}, [] {}), 0);
  EXPECT_EQ(RunWith({"mc-test"}, [] { throw InputError("a.h5", "", "bad"); }), 1);
  EXPECT_EQ(RunWith({"mc-test"}, [] { throw UsageError("no input"); }), 2);
  EXPECT_EQ(RunWith({"mc-test", "--no-such-flag"}, [] {}), 2);
  EXPECT_EQ(RunWith({"mc-test", "--threads", "0"}, [] {}), 2);
}

}  // namespace
}  // namespace mc
