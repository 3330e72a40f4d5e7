// Matching images by trigger index: frames never shift between cameras, a
// lagging or dead camera never stalls the others, late images are refused.

#include "tools/mc-record/frame_assembler.h"

#include <gtest/gtest.h>

#include <thread>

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

TEST(FrameAssembler, AFrameWaitsForEveryCameraUntilOneLagsHalfTheRing) {
  FrameAssembler assembler(2, 8);
  ASSERT_TRUE(assembler.Deliver(0, 0, Slot(0, 0)));
  std::thread writer([&] {
    // Camera 1 never delivers: frame 0 is released only when camera 0 is
    // more than 4 frames ahead, with camera 1 missing.
    const AssembledFrame* frame = assembler.TakeOldest();
    ASSERT_NE(frame, nullptr);
    EXPECT_EQ(frame->index, 0);
    EXPECT_EQ(frame->cameras[1].buffer, nullptr);
    assembler.ReleaseOldest();
  });
  for (int64_t k = 1; k <= 3; ++k) ASSERT_TRUE(assembler.Deliver(0, k, Slot(0, k)));
  EXPECT_EQ(assembler.forced(), 0);
  ASSERT_TRUE(assembler.Deliver(0, 4, Slot(0, 4)));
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
  // --frames 3: frames 1 and 2 exist in the file with both cameras missing.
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

}  // namespace
}  // namespace mc
