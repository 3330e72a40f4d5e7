// No processing stage may ever read the ground truth: mc-synth (the virtual
// studio) and mc-import (--as-points keeps the original labels) write /truth,
// and only mc-eval reads it. This test reads every
// stage's sources and fails when one of them touches the truth API or the
// group's name. (Each stage's own tests also run it on a copy made with
// CopyWithoutTruth and compare the outputs.)
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace mc {
namespace {

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The places of `needle` in `text`, as "line N".
std::vector<int> LinesWith(const std::string& text, const std::string& needle) {
  std::vector<int> lines;
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find(needle) != std::string::npos) lines.push_back(n);
  }
  return lines;
}

TEST(TruthIsolation, NoProcessingStageTouchesTheTruth) {
  const std::filesystem::path tools = test::SourceDir() / "tools";
  // Writers may build a TruthData; nobody but mc-eval may read one.
  const std::vector<std::string> writers = {"mc-synth", "mc-import"};
  const std::vector<std::string> write_words = {"TruthData", "\"/truth", "formats/stage/truth.h"};
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(tools)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = entry.path().extension().string();
    if (ext != ".cc" && ext != ".h") continue;
    const std::string tool = std::filesystem::relative(entry.path(), tools).begin()->string();
    if (tool == "mc-eval") continue;
    ++files;
    const bool writer = std::find(writers.begin(), writers.end(), tool) != writers.end();
    std::vector<std::string> forbidden = {"ReadTruth"};
    if (!writer) forbidden.insert(forbidden.end(), write_words.begin(), write_words.end());
    const std::string text = ReadText(entry.path());
    for (const std::string& needle : forbidden) {
      for (int line : LinesWith(text, needle)) {
        ADD_FAILURE() << entry.path() << ": line " << line << ": " << tool << " uses '" << needle
                      << "'; only mc-synth and mc-import write /truth and only mc-eval reads it";
      }
    }
  }
  // The scan found the tools (it would pass vacuously on a wrong path).
  EXPECT_TRUE(std::filesystem::exists(tools / "mc-synth" / "synth.cc"));
  RecordProperty("stage_sources_scanned", files);
}

TEST(TruthIsolation, TheScanWouldSeeAStageThatReadsTheTruth) {
  // The forbidden words are what a reader of /truth must write.
  const std::string eval = ReadText(test::SourceDir() / "tools/mc-eval/truth_source.cc");
  EXPECT_FALSE(LinesWith(eval, "ReadTruth").empty());
}

}  // namespace
}  // namespace mc
