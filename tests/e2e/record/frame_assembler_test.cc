// Matching images by trigger index: frames never shift between cameras, a
// lagging or dead camera never stalls the others, late images are refused.

#include "tools/mc-record/frame_assembler.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace mc {
namespace {

// Stand-ins for Aravis buffers: the assembler only passes the pointers on.
ArvBuffer* Fake(int camera, int64_t index) {
  return reinterpret_cast<ArvBuffer*>(static_cast<uintptr_t>(1 + camera * 100000 + index));
}

CameraSlot Slot(int camera, int64_t index) {
  CameraSlot slot;
  slot.buffer = Fake(camera, index);
  slot.host_timestamp_ns = index;
  return slot;
}

TEST(FrameAssembler, ImagesArrivingInAnyOrderAreMatchedByIndex) {
  FrameAssembler assembler(3, 16);
  // Camera 2 first, then 0, then 1; camera 1 drops frame 2.
  for (int64_t k = 0; k < 5; ++k) ASSERT_TRUE(assembler.Deliver(2, k, Slot(2, k)));
  for (int64_t k = 0; k < 5; ++k) ASSERT_TRUE(assembler.Deliver(0, k, Slot(0, k)));
  for (int64_t k : {0, 1, 3, 4}) ASSERT_TRUE(assembler.Deliver(1, k, Slot(1, k)));
  for (int c = 0; c < 3; ++c) assembler.CloseCamera(c);
  assembler.Finish(5);
  for (int64_t k = 0; k < 5; ++k) {
    const AssembledFrame* frame = assembler.TakeOldest();
    ASSERT_NE(frame, nullptr);
    EXPECT_EQ(frame->index, k);
    for (int c = 0; c < 3; ++c) {
      if (c == 1 && k == 2) {
        EXPECT_EQ(frame->cameras[c].buffer, nullptr);
      } else {
        EXPECT_EQ(frame->cameras[c].buffer, Fake(c, k)) << "camera " << c << " frame " << k;
      }
    }
    assembler.ReleaseOldest();
  }
  EXPECT_EQ(assembler.TakeOldest(), nullptr);
}

TEST(FrameAssembler, AFrameWaitsForEveryCameraUntilOneLagsTheWholeRing) {
  FrameAssembler assembler(2, 8);
  ASSERT_TRUE(assembler.Deliver(0, 0, Slot(0, 0)));
  std::thread writer([&] {
    // Camera 1 never delivers: frame 0 is released only when camera 0 has
    // filled the ring (frames 0-7), with camera 1 missing.
    const AssembledFrame* frame = assembler.TakeOldest();
    ASSERT_NE(frame, nullptr);
    EXPECT_EQ(frame->index, 0);
    EXPECT_EQ(frame->cameras[1].buffer, nullptr);
    assembler.ReleaseOldest();
  });
  for (int64_t k = 1; k <= 6; ++k) ASSERT_TRUE(assembler.Deliver(0, k, Slot(0, k)));
  EXPECT_EQ(assembler.forced(), 0);
  ASSERT_TRUE(assembler.Deliver(0, 7, Slot(0, 7)));
  writer.join();
  EXPECT_EQ(assembler.forced(), 1);
  // Camera 1's image of frame 0 now comes too late and is refused.
  EXPECT_FALSE(assembler.Deliver(1, 0, Slot(1, 0)));
  // A duplicate is refused as well.
  EXPECT_FALSE(assembler.Deliver(0, 3, Slot(0, 3)));
  EXPECT_TRUE(assembler.Deliver(1, 1, Slot(1, 1)));
  const AssembledFrame* frame = assembler.TakeOldest();
  ASSERT_NE(frame, nullptr);
  EXPECT_EQ(frame->index, 1);
  EXPECT_EQ(frame->cameras[1].buffer, Fake(1, 1));
  assembler.ReleaseOldest();
}

// The failure seen under a loaded ctest: one camera's images arrive several
// frame periods after the others'. Within the ring every image still finds its
// frame; beyond it the oldest frames go without the camera, and its next
// images that are inside the ring are matched again (it recovers).
TEST(FrameAssembler, ImagesSeveralPeriodsLateStillFindTheirFrameAndBeyondTheRingTheCameraRecovers) {
  constexpr int kRing = 16;
  constexpr int64_t kFrames = 60;
  FrameAssembler assembler(3, kRing);
  std::vector<std::vector<ArvBuffer*>> written(kFrames, std::vector<ArvBuffer*>(3));
  std::thread writer([&] {
    while (const AssembledFrame* frame = assembler.TakeOldest()) {
      for (int c = 0; c < 3; ++c) written[frame->index][c] = frame->cameras[c].buffer;
      assembler.ReleaseOldest();
    }
  });
  int refused = 0;
  // Frames 0-29: cameras 1 and 2 run 10 frames behind camera 0 (camera 0's
  // frame k comes with their frame k - 10).
  for (int64_t k = 0; k < 30; ++k) {
    ASSERT_TRUE(assembler.Deliver(0, k, Slot(0, k)));
    if (k >= 10) {
      for (int c : {1, 2}) ASSERT_TRUE(assembler.Deliver(c, k - 10, Slot(c, k - 10)));
    }
  }
  for (int64_t k = 20; k < 30; ++k) {
    for (int c : {1, 2}) ASSERT_TRUE(assembler.Deliver(c, k, Slot(c, k)));
  }
  EXPECT_EQ(assembler.forced(), 0);
  // Frames 30-59: camera 2 stalls for 20 frames (more than the ring), then
  // delivers its backlog 30-49 at once, then 50-59 on time.
  for (int64_t k = 30; k < 50; ++k) {
    ASSERT_TRUE(assembler.Deliver(0, k, Slot(0, k)));
    ASSERT_TRUE(assembler.Deliver(1, k, Slot(1, k)));
  }
  // The writer has forced out what the ring could not hold (frames 30-34).
  while (assembler.Depth() > kRing - 1) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  for (int64_t k = 30; k < 50; ++k) refused += !assembler.Deliver(2, k, Slot(2, k));
  for (int64_t k = 50; k < kFrames; ++k) {
    for (int c = 0; c < 3; ++c) ASSERT_TRUE(assembler.Deliver(c, k, Slot(c, k)));
  }
  for (int c = 0; c < 3; ++c) assembler.CloseCamera(c);
  assembler.Finish(kFrames);
  writer.join();

  int missing = 0;
  for (int64_t k = 0; k < kFrames; ++k) {
    for (int c = 0; c < 3; ++c) {
      if (written[k][c] == nullptr) {
        ++missing;
        EXPECT_EQ(c, 2) << "frame " << k;
        EXPECT_TRUE(k >= 30 && k < 50) << "camera 2 frame " << k;
      } else {
        EXPECT_EQ(written[k][c], Fake(c, k)) << "camera " << c << " frame " << k;
      }
    }
  }
  // Camera 0 reached frame 49 while camera 2 was still at 29: frames 30-34
  // (up to 49 - 15) went without it; its images of 35-49 were in time.
  EXPECT_EQ(missing, 5);
  EXPECT_EQ(refused, 5);
  EXPECT_EQ(assembler.forced(), 5);
}

TEST(FrameAssembler, ALostCameraNoLongerHoldsFramesBackAndTheEndFillsMissingFrames) {
  FrameAssembler assembler(2, 8);
  ASSERT_TRUE(assembler.Deliver(0, 0, Slot(0, 0)));
  assembler.CloseCamera(1);  // lost before its first image
  const AssembledFrame* frame = assembler.TakeOldest();
  ASSERT_NE(frame, nullptr);
  EXPECT_EQ(frame->cameras[0].buffer, Fake(0, 0));
  EXPECT_EQ(frame->cameras[1].buffer, nullptr);
  assembler.ReleaseOldest();
  assembler.CloseCamera(0);
  // --frame-count 3: frames 1 and 2 exist in the file with both cameras missing.
  assembler.Finish(3);
  for (int64_t k = 1; k < 3; ++k) {
    frame = assembler.TakeOldest();
    ASSERT_NE(frame, nullptr);
    EXPECT_EQ(frame->index, k);
    EXPECT_EQ(frame->cameras[0].buffer, nullptr);
    assembler.ReleaseOldest();
  }
  EXPECT_EQ(assembler.TakeOldest(), nullptr);
  EXPECT_FALSE(assembler.Deliver(0, 5, Slot(0, 5)));  // after the end
}

// SIGTERM reaches the capture threads at slightly different triggers: cameras
// 0 and 2 stop after 3 triggers, camera 1 after 4. Frame 3 is beyond the
// recording's end (Finish(3)) and must not be written with two cameras
// missing just because they closed (the cause of the "last frame missing
// after a stop" seen before).
TEST(FrameAssembler, FramesAfterWhereAFinishedCameraStoppedWaitForTheEnd) {
  FrameAssembler assembler(3, 16);
  std::atomic<int> taken{0};
  std::vector<int64_t> indices;
  std::thread writer([&] {
    while (const AssembledFrame* frame = assembler.TakeOldest()) {
      indices.push_back(frame->index);
      for (int c = 0; c < 3; ++c) EXPECT_NE(frame->cameras[c].buffer, nullptr);
      assembler.ReleaseOldest();
      taken.fetch_add(1);
    }
  });
  for (int64_t k = 0; k < 4; ++k) ASSERT_TRUE(assembler.Deliver(1, k, Slot(1, k)));
  for (int c : {0, 2}) {
    for (int64_t k = 0; k < 3; ++k) ASSERT_TRUE(assembler.Deliver(c, k, Slot(c, k)));
  }
  assembler.CloseCamera(1, 4);
  assembler.CloseCamera(0, 3);
  assembler.CloseCamera(2, 3);
  while (taken.load() < 3) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(taken.load(), 3) << "frame 3 was written before the end was known";
  assembler.Finish(3);
  writer.join();
  EXPECT_EQ(indices, (std::vector<int64_t>{0, 1, 2}));
  EXPECT_EQ(assembler.forced(), 0);
}

TEST(FrameAssembler, ACaptureWaitsWhileTheRingIsFull) {
  FrameAssembler assembler(1, 4);
  for (int64_t k = 0; k < 4; ++k) ASSERT_TRUE(assembler.Deliver(0, k, Slot(0, k)));
  bool delivered = false;
  std::thread capture([&] { delivered = assembler.Deliver(0, 4, Slot(0, 4)); });
  const AssembledFrame* frame = assembler.TakeOldest();
  ASSERT_NE(frame, nullptr);
  assembler.ReleaseOldest();
  capture.join();
  EXPECT_TRUE(delivered);
  EXPECT_EQ(assembler.Depth(), 4);
}

// Every camera's next image is beyond the ring while a camera has skipped
// the triggers of the oldest frames (an overloaded machine): the blocked
// images say their cameras have nothing for the frames before them, so those
// are written without them and the captures go on. This deadlocked once in
// record_bench: the writer waited for the camera, the cameras for room.
TEST(FrameAssembler, CapturesWaitingBeyondTheRingDoNotHoldBackTheFramesTheySkipped) {
  FrameAssembler assembler(2, 4);
  for (int64_t k = 0; k < 3; ++k) ASSERT_TRUE(assembler.Deliver(0, k, Slot(0, k)));
  ASSERT_TRUE(assembler.Deliver(1, 0, Slot(1, 0)));
  const AssembledFrame* first = assembler.TakeOldest();
  ASSERT_NE(first, nullptr);
  assembler.ReleaseOldest();
  // The ring holds frames 1-4: camera 0 skipped 3 and 4, camera 1 skipped 1-5.
  std::atomic<int> delivered{0};
  std::thread capture0([&] { delivered += assembler.Deliver(0, 5, Slot(0, 5)); });
  std::thread capture1([&] { delivered += assembler.Deliver(1, 6, Slot(1, 6)); });
  std::atomic<bool> done{false}, timed_out{false};
  std::thread watchdog([&] {
    for (int i = 0; i < 100 && !done.load(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (!done.load()) {
      timed_out = true;
      assembler.Finish(0);  // unblock everyone: the test fails below
    }
  });
  std::vector<int64_t> with_camera0, with_camera1;
  for (int64_t k = 1; k <= 5; ++k) {
    const AssembledFrame* frame = assembler.TakeOldest();
    if (frame == nullptr) break;
    EXPECT_EQ(frame->index, k);
    if (frame->cameras[0].buffer != nullptr) with_camera0.push_back(k);
    if (frame->cameras[1].buffer != nullptr) with_camera1.push_back(k);
    assembler.ReleaseOldest();
  }
  done = true;
  watchdog.join();
  capture0.join();
  capture1.join();
  EXPECT_FALSE(timed_out.load()) << "the writer and the captures waited for each other";
  EXPECT_EQ(delivered.load(), 2);
  EXPECT_EQ(with_camera0, (std::vector<int64_t>{1, 2, 5}));
  EXPECT_TRUE(with_camera1.empty());
}

}  // namespace
}  // namespace mc
