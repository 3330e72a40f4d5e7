// TriangulateFrame allocates nothing once its workspace and output have grown
// to the frames seen: counts every malloc of the process (Eigen's and
// operator new's) while it runs.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

#include "tests/tools/mc-triangulate/frame_test_data.h"

#if defined(__SANITIZE_ADDRESS__)
#define MC_COUNT_MALLOC 0  // the sanitizer owns malloc
#elif defined(__GLIBC__)
#define MC_COUNT_MALLOC 1
#else
#define MC_COUNT_MALLOC 0
#endif

#if MC_COUNT_MALLOC
namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

// glibc's own entry points: this executable's malloc interposes the C
// library's for the whole process, operator new and Eigen included.
extern "C" void* __libc_malloc(size_t size);
extern "C" void* __libc_realloc(void* pointer, size_t size);
extern "C" void* malloc(size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
  return __libc_malloc(size);
}
extern "C" void* realloc(void* pointer, size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
  return __libc_realloc(pointer, size);
}
#endif

namespace mc {
namespace {

long CountAllocations(const std::function<void()>& body) {
#if MC_COUNT_MALLOC
  allocations = 0;
  counting = true;
  body();
  counting = false;
  return allocations;
#else
  body();
  return 0;
#endif
}

TEST(TriangulateAllocation, FramesAllocateNothingOnceTheWorkspaceHasGrown) {
#if !MC_COUNT_MALLOC
  GTEST_SKIP() << "malloc cannot be counted in this build (sanitizer or not glibc)";
#endif
  const Calibration calibration = test::Studio10();
  TriangulationParams params = test::VolumeParams(calibration);
  params.camera_max_residual_px.assign(calibration.cameras.size(), 0.2);
  const TriangulationRig rig(calibration.cameras, params);
  // The counter sees allocations at all.
  EXPECT_GE(CountAllocations([] { delete new std::vector<int>(10); }), 1);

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
        CountAllocations([&] { TriangulateFrame(rig, frames[f].spans, &workspace, &out); });
    EXPECT_EQ(count, 0) << "frame " << f;
    EXPECT_GT(out.points.size(), 0u);
  }
}

}  // namespace
}  // namespace mc
