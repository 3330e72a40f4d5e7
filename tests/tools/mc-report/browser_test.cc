// The report in a real browser: headless Chromium (Debian's) opens a page
// written by mc-report from file://, and report_browser.py (beside this file,
// stdlib Python over the DevTools pipe) checks the ready flag, no console
// errors, markers drawn where they project in the screenshot, data in every
// plot, the frame slider changing the view, and marker selection.
//
// Skipped, with a message, when chromium is not on PATH
// (scripts/install-deps installs it).

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "tests/tools/mc-report/report_test_trial.h"
#include "tools/mc-report/report.h"

namespace mc {
namespace {

TEST(ReportBrowserTest, ChromiumShowsMarkersPlotsAndFollowsTheSlider) {
  if (test::RunCommand("command -v chromium").exit_code != 0) {
    GTEST_SKIP() << "chromium is not on PATH: this test opens the report in a real headless "
                    "browser (install it with scripts/install-deps or apt-get install chromium)";
  }
  test::TempDir dir;
  const test::ReportTrial trial = test::SynthesizeReportTrial(dir, "walk", 2.0);
  ReportOptions options;
  options.input_paths = {trial.c2d, trial.m3d, trial.labels, trial.pose};
  options.output_path = dir.File("walk.html");
  RunReport(options);

  const std::string script =
      (test::SourceDir() / "tests/tools/mc-report/report_browser.py").string();
  const test::CommandResult run =
      test::RunCommand("/usr/bin/python3 '" + script + "' --page '" + options.output_path +
                       "' --shots '" + dir.File("shots") + "'");
  EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
  // The driver's figures, for the log: markers checked, pixels changed.
  std::printf("%s", run.out.c_str());
}

}  // namespace
}  // namespace mc
