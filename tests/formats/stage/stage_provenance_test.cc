#include "formats/stage/stage_provenance.h"

#include <gtest/gtest.h>

#include "formats/stage/points_file.h"
#include "mocap/version.h"
#include "tests/formats/stage/stage_test_data.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

TEST(StageProvenance, NamesTheStageAndSkipsOptionsNotGiven) {
  Provenance provenance = StageProvenance("mc-solve", "mc-solve a.labels.h5 -o a.pose.h5",
                                          {"a.labels.h5", "", "subject.yaml"}, {});
  EXPECT_EQ(provenance.creator, "mc-solve");
  EXPECT_EQ(provenance.creator_version, kVersion);
  EXPECT_EQ(provenance.command_line, "mc-solve a.labels.h5 -o a.pose.h5");
  EXPECT_EQ(provenance.inputs, (std::vector<std::string>{"a.labels.h5", "subject.yaml"}));
  EXPECT_TRUE(provenance.history.empty());
}

TEST(StageProvenance, CarriesTheHistoryOfTheStageFilesRead) {
  test::TempDir dir;
  std::string points_path = dir.File("trial.m3d.h5");
  Provenance written = test::SampleProvenance("mc-triangulate");
  WritePointsFile(points_path, test::SamplePoints(), written);

  Provenance provenance =
      StageProvenance("mc-label", "mc-label ...", {points_path, "model.yaml"}, {points_path});
  ASSERT_EQ(provenance.history.size(), written.history.size() + 1);
  EXPECT_EQ(provenance.history.front(), written.history.front());
  // The file read is the newest step: its creator, version and command line.
  EXPECT_EQ(
      provenance.history.back().rfind("mc-triangulate " + written.creator_version + " at ", 0), 0u);
  EXPECT_NE(provenance.history.back().find(": " + written.command_line), std::string::npos);
}

}  // namespace
}  // namespace mc
