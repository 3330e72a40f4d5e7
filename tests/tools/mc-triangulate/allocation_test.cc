// TriangulateFrame allocates nothing once its workspace and output have grown
// to the frames seen: counts every malloc of the process (Eigen's and
// operator new's) while it runs.

#include <gtest/gtest.h>

#include <cstdlib>

#include "tests/support/allocation_counter.h"
#include "tests/tools/mc-triangulate/frame_test_data.h"

namespace mc {
namespace {

TEST(TriangulateAllocation, FramesAllocateNothingOnceTheWorkspaceHasGrown) {
  if (!test::kCanCountAllocations) {
    GTEST_SKIP() << "malloc cannot be counted in this build (sanitizer or not glibc)";
  }
  const Calibration calibration = test::Studio10();
  TriangulationParams params = test::VolumeParams(calibration);
  params.camera_max_residual_px.assign(calibration.cameras.size(), 0.2);
  const TriangulationRig rig(calibration.cameras, params);
  // The counter sees allocations at all.
  EXPECT_GE(test::CountAllocations([] { delete new std::vector<int>(10); }), 1);

  // Frames of 10 to 160 markers, with a merged pair and a stray blob.
  std::vector<test::SyntheticFrame> frames;
  for (int markers : {160, 10, 80, 40, 120}) {
    test::SyntheticFrame frame = test::ProjectPoints(
        calibration, test::RandomPoints(calibration, markers, markers), 0.05, markers + 1);
    frame.AddBlob(3, Eigen::Vector2d(100, 200), 2.0, -1);
    frame.Finish();
    frames.push_back(std::move(frame));
  }
  TriangulationWorkspace workspace;
  FramePoints out;
  // The first pass grows the buffers; the second must not allocate.
  for (const test::SyntheticFrame& frame : frames) {
    TriangulateFrame(rig, frame.spans, &workspace, &out);
  }
  for (size_t f = 0; f < frames.size(); ++f) {
    const long count =
        test::CountAllocations([&] { TriangulateFrame(rig, frames[f].spans, &workspace, &out); });
    EXPECT_EQ(count, 0) << "frame " << f;
    EXPECT_GT(out.points.size(), 0u);
  }
  // Replaying a frame's virtual markers recorded by a pass under the loose
  // limit (mc-triangulate's writing pass) allocates nothing either.
  const TriangulationRig loose_rig(calibration.cameras, test::VolumeParams(calibration));
  std::vector<VirtualMarkerRecord> records(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    TriangulateFrame(loose_rig, frames[f].spans, {}, &workspace, &out, &records[f], nullptr);
  }
  for (size_t f = 0; f < frames.size(); ++f) {
    const long count = test::CountAllocations([&] {
      TriangulateFrame(rig, frames[f].spans, {}, &workspace, &out, nullptr, &records[f]);
    });
    EXPECT_EQ(count, 0) << "replayed frame " << f;
    EXPECT_GT(records[f].entries.size(), 0u);
  }
}

}  // namespace
}  // namespace mc
