// mc-label must not depend on the last digits of the model: two subject
// models calibrated from the same data differ by ~1e-16 (threaded sums in
// another order), and a start search that flipped on that once kept a turned
// head for 30 frames (issue 9, the Plug-in Gait walk).

#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/tools/mc-label/label_trial.h"

namespace mc {
namespace {

using test::LabelAndScore;
using test::ModelPath;
using test::TrialSpec;

// The model file's text with every decimal number scaled by 1 + u * relative,
// u uniform in [-1, 1] (seeded); comment lines are left alone.
std::string PerturbedModelText(const std::string& path, double relative, uint32_t seed) {
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::string out;
  bool comment = false;
  for (size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '\n') comment = false;
    if (c == '#') comment = true;
    const bool starts_number = !comment &&
                               (std::isdigit(static_cast<unsigned char>(c)) ||
                                (c == '-' && i + 1 < text.size() &&
                                 std::isdigit(static_cast<unsigned char>(text[i + 1])))) &&
                               (i == 0 || !(std::isalnum(static_cast<unsigned char>(text[i - 1])) ||
                                            text[i - 1] == '_' || text[i - 1] == '.'));
    if (!starts_number) {
      out += c;
      ++i;
      continue;
    }
    size_t end = i + 1;
    while (end < text.size() && (std::isalnum(static_cast<unsigned char>(text[end])) ||
                                 text[end] == '.' || text[end] == '-' || text[end] == '+')) {
      ++end;
    }
    const std::string token = text.substr(i, end - i);
    char* parsed_end = nullptr;
    const double value = std::strtod(token.c_str(), &parsed_end);
    if (token.find('.') == std::string::npos || parsed_end != token.c_str() + token.size()) {
      out += token;  // integers (counts, indices) and anything else stay
    } else {
      char printed[40];
      std::snprintf(printed, sizeof(printed), "%.17g", value * (1 + u(rng) * relative));
      out += printed;
    }
    i = end;
  }
  return out;
}

// The Plug-in Gait marker set on human41 (four head markers on one link, the
// set of the real walk that flipped): the model perturbed by 1e-12 in three
// ways labels the same, and right.
TEST(LabelPerturbedModel, TinyModelDifferencesGiveTheSameCorrectLabels) {
  test::TempDir dir;
  TrialSpec spec;
  spec.model = "human41";
  spec.markers = (test::SourceDir() / "models" / "human41.plugin_gait.yaml").string();
  spec.motion = "walk";
  spec.duration_s = 2.0;
  test::SynthesizePoints(spec, dir, "t");

  const test::LabeledTrial reference =
      LabelAndScore(dir, "t", ModelPath("human41"), spec.markers, LabelOptions());
  std::printf("unperturbed: %s\n", test::Describe(reference.score).c_str());
  ASSERT_GT(reference.score.marker_frames, 0);
  EXPECT_GE(reference.score.correct_rate, 0.999) << test::Describe(reference.score);
  EXPECT_LE(reference.score.swap_max_frames, 3);

  for (uint32_t seed = 1; seed <= 3; ++seed) {
    const std::string model_path = dir.File("perturbed" + std::to_string(seed) + ".yaml");
    {
      std::ofstream out(model_path);
      out << PerturbedModelText(ModelPath("human41"), 1e-12, seed);
    }
    const test::LabeledTrial trial =
        LabelAndScore(dir, "t", model_path, spec.markers, LabelOptions());
    std::printf("perturbed (seed %u): %s\n", seed, test::Describe(trial.score).c_str());
    EXPECT_GE(trial.score.correct_rate, 0.999)
        << "seed " << seed << ": " << test::Describe(trial.score);
    EXPECT_LE(trial.score.swap_max_frames, 3) << "seed " << seed;
    ASSERT_EQ(trial.labels.point_index.size(), reference.labels.point_index.size());
    int64_t differ = 0;
    for (size_t i = 0; i < trial.labels.point_index.size(); ++i) {
      differ += trial.labels.point_index[i] != reference.labels.point_index[i] ? 1 : 0;
    }
    EXPECT_LE(differ, static_cast<int64_t>(0.001 * reference.score.marker_frames))
        << "seed " << seed << ": " << differ << " labels differ from the unperturbed model's";
  }
}

// The real case: the Plug-in Gait walk (shared data) imported as damaged
// points, labeled with its calibrated subject model and with copies of it
// perturbed by 1e-12 (five each for two seeds of damage). Before the start
// search's denser headings about one model in six flipped the first frame's
// start and kept a turned head for 17-30 frames.
TEST(LabelPerturbedModel, PlugInGaitWalkDoesNotFlipOnTinyModelDifferences) {
#if defined(__SANITIZE_ADDRESS__)
  // ~5 min under ASan (a calibration and 12 labelings); the synthetic test
  // above runs there, this one in the Release build (~6 s).
  GTEST_SKIP() << "skipped under the sanitizers (too slow); run in the Release build";
#endif
  MC_REQUIRE_SHARED_DATA("markers/PiG_Motion-FlatFoot-Full.c3d");
  const std::string static_trial =
      (test::SharedDataDir() / "markers" / "PiG_Calibration-FlatFoot-Full.c3d").string();
  if (!std::filesystem::exists(static_trial)) GTEST_SKIP() << static_trial << " is absent";
  test::TempDir dir;
  auto run = [](const std::string& command) {
    const test::CommandResult result = test::RunCommand(command);
    EXPECT_EQ(result.exit_code, 0) << command << "\n" << result.err;
    return result;
  };
  std::string trials;
  const std::vector<std::string> c3d = {static_trial, shared_path.string()};
  for (size_t i = 0; i < c3d.size(); ++i) {
    const std::string labels = dir.File("trial" + std::to_string(i) + ".labels.h5");
    run(test::ToolPath("mc-import") + " -q " + c3d[i] + " -o " + labels +
        " --strip-subject-prefix");
    trials += " --trial " + labels;
  }
  const std::string model = dir.File("subject.yaml");
  run(test::ToolPath("mc-calibrate") + " -q subject " + ModelPath("human41") + " --markers " +
      (test::SourceDir() / "models" / "human41.plugin_gait.yaml").string() + trials + " -o " +
      model + " --max-frames 100 --max-iterations 20 --threads 2");
  auto value = [](const std::string& json, const std::string& key) {
    const size_t at = json.find("\"" + key + "\":");
    return at == std::string::npos ? -1.0 : std::stod(json.substr(at + key.size() + 3));
  };
  int failures = 0, runs = 0;
  for (const int damage : {1, 2}) {
    const std::string points = dir.File("s" + std::to_string(damage) + ".m3d.h5");
    run(test::ToolPath("mc-import") + " -q " + shared_path.string() + " -o " + points +
        " --strip-subject-prefix --as-points --shuffle --drop-fraction 0.05 --ghost-fraction 0.03"
        " --seed " +
        std::to_string(damage));
    for (uint32_t seed = 0; seed <= 5; ++seed) {
      const std::string perturbed = dir.File("m" + std::to_string(seed) + ".yaml");
      {
        std::ofstream out(perturbed);
        out << PerturbedModelText(model, seed == 0 ? 0.0 : 1e-12, seed);
      }
      const std::string labels = dir.File("l.labels.h5");
      run(test::ToolPath("mc-label") + " -q " + points + " --model " + perturbed + " --up z -o " +
          labels);
      const test::CommandResult eval = run(test::ToolPath("mc-eval") + " --json " + labels);
      const double rate = value(eval.out, "correct") / value(eval.out, "marker_frames");
      const double swap = value(eval.out, "swap_max_frames");
      std::printf("damage seed %d, model perturbation %u: correct %.4f %%, longest swap %.0f\n",
                  damage, seed, 100 * rate, swap);
      ++runs;
      if (rate < 0.999 || swap > 3) ++failures;
    }
  }
  EXPECT_EQ(failures, 0) << failures << " of " << runs
                         << " labelings below 99.9 % or with a swap over 3 frames";
}

}  // namespace
}  // namespace mc
