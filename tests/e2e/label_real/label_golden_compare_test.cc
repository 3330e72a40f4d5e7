// scripts/label_golden.sh compare: beside its whole-file verdict (h5diff of
// every dataset), a per-trial verdict on the labels alone, so that a change
// moving only the tracker's pose or the confidences reads as "same labels".
// Three pairs of small labels files written with h5py: identical, pose only
// changed, one flag changed.

#include <gtest/gtest.h>

#include <string>

#include "tests/support/test_support.h"

namespace mc {
namespace {

constexpr const char* kPython = "/usr/bin/python3";

// Writes A/NAME.labels.h5 and B/NAME.labels.h5 (4 frames, 3 markers) for
// each NAME: identical ("same"), B's tracking pose moved ("pose"), one of B's
// flags changed ("flag").
constexpr const char* kWriteScript = R"(import sys, h5py, numpy as np
def write(path, pose, flag):
    with h5py.File(path, 'w') as f:
        g = f.create_group('labels')
        g['point_index'] = np.array([[0, 1, -1], [1, 0, 2], [0, 1, 2], [2, 1, 0]], np.int32)
        flags = np.ones((4, 3), np.uint8)
        flags[2, 1] = flag
        g['flags'] = flags
        g['confidence'] = np.full((4, 3), 0.9, np.float32)
        g['tracking_pose'] = np.full((4, 5), pose)
a, b = sys.argv[1], sys.argv[2]
for name, pose, flag in [('same', 0.5, 1), ('pose', 0.25, 1), ('flag', 0.5, 5)]:
    write(a + '/' + name + '.labels.h5', 0.5, 1)
    write(b + '/' + name + '.labels.h5', pose, flag)
)";

bool HavePythonAndH5diff() {
  return test::RunCommand(std::string(kPython) + " -c 'import h5py, numpy'").exit_code == 0 &&
         test::RunCommand("command -v h5diff").exit_code == 0;
}

TEST(LabelGoldenCompare, SaysWhichTrialsKeepTheirLabelsBesideTheWholeFileVerdict) {
  if (!HavePythonAndH5diff()) GTEST_SKIP() << "needs /usr/bin/python3 with h5py and h5diff";
  test::TempDir dir;
  const std::string a = dir.File("a"), b = dir.File("b");
  ASSERT_EQ(test::RunCommand("mkdir -p " + a + " " + b).exit_code, 0);
  test::WriteTextFile(dir.File("write.py"), kWriteScript);
  const test::CommandResult made =
      test::RunCommand(std::string(kPython) + " " + dir.File("write.py") + " " + a + " " + b);
  ASSERT_EQ(made.exit_code, 0) << made.err;

  const std::string script = (test::SourceDir() / "scripts/label_golden.sh").string();
  const test::CommandResult run = test::RunCommand(script + " compare " + a + " " + b);
  // Any difference still fails the comparison.
  EXPECT_EQ(run.exit_code, 1) << run.out << run.err;
  EXPECT_NE(run.out.find("same    same.labels.h5  labels: same"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("DIFFERS pose.labels.h5  labels: same"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("DIFFERS flag.labels.h5  labels: DIFFER"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("3 files compared: 1 identical, 2 with the same labels"),
            std::string::npos)
      << run.out;

  const test::CommandResult alike = test::RunCommand(script + " compare " + a + " " + a);
  EXPECT_EQ(alike.exit_code, 0) << alike.out << alike.err;
  EXPECT_NE(alike.out.find("3 files compared: 3 identical, 3 with the same labels"),
            std::string::npos)
      << alike.out;
}

}  // namespace
}  // namespace mc
