#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/util/allocator.h"
#include "core/util/atomic_file.h"
#include "core/util/error.h"
#include "core/util/flag_aliases.h"
#include "core/util/options_check.h"
#include "core/util/parallel.h"
#include "core/util/statistics.h"
#include "core/util/tool_main.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

// The "THPeligible:" value of the mapping that holds `address` in
// /proc/self/smaps, or -1.
int HugePageEligible(const void* address) {
  std::ifstream smaps("/proc/self/smaps");
  const uintptr_t a = reinterpret_cast<uintptr_t>(address);
  bool inside = false;
  for (std::string line; std::getline(smaps, line);) {
    uintptr_t begin = 0, end = 0;
    char dash = 0;
    std::istringstream range(line);
    if (range >> std::hex >> begin >> dash >> end && dash == '-') {
      inside = a >= begin && a < end;
    } else if (inside && line.rfind("THPeligible:", 0) == 0) {
      return std::stoi(line.substr(12));
    }
  }
  return -1;
}

TEST(KeepFreedMemoryForReuse, LaterHeapArraysMayTakeHugePages) {
  if (test::kSanitized) GTEST_SKIP() << "AddressSanitizer's allocator: nothing to arrange";
  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string setting((std::istreambuf_iterator<char>(thp)), std::istreambuf_iterator<char>());
  if (setting.empty() || setting.find("[never]") != std::string::npos) {
    GTEST_SKIP() << "transparent huge pages are off here (" << setting << ")";
  }
  KeepFreedMemoryForReuse();
  // Below M_MMAP_THRESHOLD: from the heap, above the filler that aligns it.
  std::vector<uint8_t> small(100 << 10, 1), large(8 << 20, 1);
  EXPECT_EQ(HugePageEligible(small.data()), 1);
  EXPECT_EQ(HugePageEligible(large.data()), 1);
}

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
  EXPECT_EQ(RunWith({"mc-test"}, [] { Require(false, "TestOptions", "ratio", "must be > 0"); }), 2);
  EXPECT_EQ(RunWith({"mc-test", "--no-such-flag"}, [] {}), 2);
  EXPECT_EQ(RunWith({"mc-test", "--threads", "0"}, [] {}), 2);
}

TEST(FlagAliases, OldSpellingsBecomeTheNewOnesWithOneWarningEach) {
  const FlagAlias aliases[] = {{"--calib", "--calibration"}, {"--rate", "--rate-hz"}};
  const char* argv[] = {"mc-test",        "--calib", "a.yaml", "--rate=30", "--calibration-x",
                        "--calib=b.yaml", "in.h5",   "--",     "--calib"};
  std::vector<std::string> warnings;
  const std::vector<std::string> args = RewriteFlagAliases(9, argv, aliases, &warnings);
  EXPECT_EQ(args,
            (std::vector<std::string>{"--calibration", "a.yaml", "--rate-hz=30", "--calibration-x",
                                      "--calibration=b.yaml", "in.h5", "--", "--calib"}));
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0],
            "--calib is an old spelling of --calibration: it still works, use --calibration");

  // Through RunTool: the option gets the value; --help would show only the new name.
  CLI::App app("test tool", "mc-test");
  CommonOptions options;
  AddCommonOptions(app, &options);
  std::string calibration;
  app.add_option("--calibration", calibration);
  std::vector<std::string> words = {"mc-test", "--calib", "c.yaml"};
  std::vector<char*> raw;
  for (auto& w : words) raw.push_back(w.data());
  EXPECT_EQ(RunTool(app, 3, raw.data(), &options, aliases, [] {}), 0);
  EXPECT_EQ(calibration, "c.yaml");
  EXPECT_EQ(app.help().find("--calib "), std::string::npos);
}

TEST(Median, OddCountsGiveTheMiddleAndEvenCountsTheUpperMiddle) {
  EXPECT_EQ(Median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(Median({4.0, 1.0, 3.0, 2.0}), 3.0);  // not 2.5: the callers' figures use this
  EXPECT_EQ(Median({7.0}), 7.0);
  EXPECT_TRUE(std::isnan(Median({})));
  EXPECT_EQ(Median({}, 0.0), 0.0);
  std::vector<float> values = {5.0f, -1.0f, 2.0f, 9.0f, 0.5f, 3.0f};
  EXPECT_EQ(MedianInPlace(std::span<float>(values)), 3.0f);
}

TEST(Median, MatchesTheSortedMiddleOnRandomData) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int n = 1; n < 40; ++n) {
    std::vector<double> values(n);
    for (double& v : values) v = normal(rng);
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(Median(values), sorted[n / 2]) << n;
  }
}

TEST(RunningMedian, IsTheMedianOfTheLastNValuesAndStartsOverOnClear) {
  RunningMedian<5> running;
  EXPECT_EQ(running.size(), 0);
  EXPECT_TRUE(std::isnan(running.Median()));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(0, 1);
  std::vector<double> all;
  for (int i = 0; i < 23; ++i) {
    if (i == 13) {
      running.Clear();
      all.clear();
      EXPECT_EQ(running.size(), 0);
    }
    all.push_back(uniform(rng));
    running.Add(all.back());
    const std::vector<double> window(all.end() - std::min<size_t>(all.size(), 5), all.end());
    EXPECT_EQ(running.size(), static_cast<int>(window.size()));
    EXPECT_EQ(running.Median(), Median(window)) << i;
  }
}

TEST(OptionsCheck, RequireNamesTheStructTheFieldAndTheRule) {
  EXPECT_NO_THROW(Require(true, "TrackerOptions", "outlier_ratio", "must be > 0"));
  try {
    Require(false, "TrackerOptions", "outlier_ratio", "must be > 0");
    FAIL() << "no throw";
  } catch (const OptionsError& e) {
    EXPECT_STREQ(e.what(), "TrackerOptions.outlier_ratio must be > 0");
  }
  // A usage error: RunTool exits 2 (RunTool.MapsOutcomesToExitCodes).
  EXPECT_THROW(Require(false, "A", "b", "c"), UsageError);
}

}  // namespace
}  // namespace mc
