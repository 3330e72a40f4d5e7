#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <memory>

#include "formats/hdf5/bulk_chunks.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/truth.h"
#include "tests/formats/stage/stage_test_data.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::ExpectEqual;

TEST(StageRoundTrip, Centroids) {
  test::TempDir dir;
  std::string path = dir.File("trial.c2d.h5");
  CentroidsData data = test::SampleCentroids();
  WriteCentroidsFile(path, data, test::SampleProvenance("mc-centroid"));
  CentroidsData read = ReadCentroidsFile(path);
  ExpectEqual(data, read);
  EXPECT_EQ(read.num_frames(), 5);
  EXPECT_EQ(read.num_cameras(), 3);
  EXPECT_EQ(read.Status(1, 2), FrameStatus::kMissing);
  EXPECT_EQ(read.Status(3, 0), FrameStatus::kIncomplete);
  EXPECT_TRUE(read.Range(1, 2).empty());
  std::span<const Centroid> range = read.Range(2, 1);
  ASSERT_EQ(range.size(), 3u);
  EXPECT_EQ(range[0].x, data.centroids[data.offsets[2 * 3 + 1]].x);
  EXPECT_EQ(ReadFileKind(path), FileKind::kCentroids);
  // Nothing else is left beside the output.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);
}

// Every stored chunk of the centroid arrays of file `one` and `other`: the
// same bytes and filter masks; *compared counts them.
void ExpectSameCentroidChunks(const std::string& one, const std::string& other, int* compared) {
  const h5::File a = h5::File::Open(one), b = h5::File::Open(other);
  *compared = 0;
  for (const char* path :
       {"/centroids/offsets", "/centroids/x", "/centroids/y", "/centroids/radius",
        "/centroids/area", "/centroids/peak", "/centroids/sum_intensity", "/centroids/roundness",
        "/centroids/flags", "/centroids/status"}) {
    const h5::Dataset da = a.OpenDataset(path), db = b.OpenDataset(path);
    ASSERT_EQ(da.dims(), db.dims()) << path;
    std::vector<uint8_t> bytes_a, bytes_b;
    uint32_t mask_a = 0, mask_b = 0;
    for (hsize_t row = 0; row < da.dims()[0]; row += da.ChunkDims()[0]) {
      h5::Dims offset(da.dims().size(), 0);
      offset[0] = row;
      ASSERT_TRUE(da.ReadChunk(offset, &bytes_a, &mask_a)) << path;
      ASSERT_TRUE(db.ReadChunk(offset, &bytes_b, &mask_b)) << path;
      EXPECT_EQ(bytes_a, bytes_b) << path << " row " << row;
      EXPECT_EQ(mask_a, mask_b) << path << " row " << row;
      ++*compared;
    }
  }
}

// The values the centroid arrays queue (h5::DeferredBulkWrites), in bytes.
size_t QueuedBytes(const CentroidsData& data) {
  return data.centroids.size() * (7 * sizeof(float) + sizeof(uint32_t)) +
         data.offsets.size() * sizeof(int64_t) + data.status.size();
}

// mc-centroid deflates the arrays on its threads (h5::DeferredBulkWrites):
// the same values and the same stored chunks, byte for byte, as on one.
TEST(StageRoundTrip, CentroidsWrittenOnSeveralThreadsStoreTheSameChunks) {
  test::TempDir dir;
  const CentroidsData data = test::SampleCentroids(400, 10);
  const TruthData truth = test::SampleTruth(400, data.centroids.size(), 0, 10);
  const std::string one = dir.File("one.c2d.h5"), three = dir.File("three.c2d.h5");
  WriteCentroidsFile(one, data, test::SampleProvenance("mc-centroid"), &truth, 1);
  WriteCentroidsFile(three, data, test::SampleProvenance("mc-centroid"), &truth, 3);
  ExpectEqual(data, ReadCentroidsFile(three));
  int compared = 0;
  ExpectSameCentroidChunks(one, three, &compared);
  EXPECT_GE(compared, 10);
}

// Below kDeferredParallelMinBytes of queued values the chunks are encoded on
// the calling thread, above it on `threads`: the same chunks either side,
// and the same as written one by one (threads 1) or forced either way.
TEST(StageRoundTrip, CentroidsStoreTheSameChunksEitherSideOfTheParallelEncodeThreshold) {
  test::TempDir dir;
  for (const int frames : {50, 400}) {
    SCOPED_TRACE(frames);
    const CentroidsData data = test::SampleCentroids(frames, 10);
    const bool above = QueuedBytes(data) > h5::kDeferredParallelMinBytes;
    EXPECT_EQ(above, frames == 400) << QueuedBytes(data) << " bytes queued";
    const std::string one = dir.File("one.c2d.h5"), three = dir.File("three.c2d.h5");
    WriteCentroidsFile(one, data, test::SampleProvenance("mc-centroid"), nullptr, 1);
    WriteCentroidsFile(three, data, test::SampleProvenance("mc-centroid"), nullptr, 3);
    ExpectEqual(data, ReadCentroidsFile(three));
    int compared = 0;
    ExpectSameCentroidChunks(one, three, &compared);
    EXPECT_GE(compared, 10);
    // Forced: on three threads whatever the size, and on the calling one.
    for (const size_t min_parallel_bytes : {size_t{0}, SIZE_MAX}) {
      const std::string forced = dir.File("forced.c2d.h5");
      {
        h5::File file = h5::File::Create(forced);
        h5::DeferredBulkWrites deferred(3, min_parallel_bytes);
        WriteCentroids(file, data, test::SampleProvenance("mc-centroid"), nullptr);
        deferred.Finish(file.name());
        file.Close();
      }
      ExpectEqual(data, ReadCentroidsFile(forced));
      ExpectSameCentroidChunks(three, forced, &compared);
      EXPECT_GE(compared, 10);
    }
  }
}

TEST(StageRoundTrip, CentroidsPositionAndRadiusOnly) {
  // What mc-triangulate reads: every centroid's x, y and radius as written,
  // the rest 0, and the frames, cameras and status as in a full read.
  test::TempDir dir;
  std::string path = dir.File("trial.c2d.h5");
  const CentroidsData data = test::SampleCentroids();
  WriteCentroidsFile(path, data, test::SampleProvenance("mc-centroid"));
  const CentroidsData read = ReadCentroidsFile(path, CentroidFields::kPositionAndRadius);
  CentroidsData expected = data;
  for (Centroid& c : expected.centroids) c = Centroid{.x = c.x, .y = c.y, .radius = c.radius};
  ExpectEqual(expected, read);
  bool any_other = false;
  for (const Centroid& c : data.centroids) any_other |= c.area != 0 || c.flags != 0;
  EXPECT_TRUE(any_other) << "the sample should have fields a full read fills in";
}

TEST(StageRoundTrip, EmptyCentroids) {
  test::TempDir dir;
  std::string path = dir.File("empty.c2d.h5");
  CentroidsData data;
  data.trial.frame_rate_hz = 30;
  data.offsets = {0};
  WriteCentroidsFile(path, data, test::SampleProvenance("mc-centroid"));
  CentroidsData read = ReadCentroidsFile(path);
  ExpectEqual(data, read);
  EXPECT_EQ(read.num_frames(), 0);
}

TEST(StageRoundTrip, Points) {
  test::TempDir dir;
  std::string path = dir.File("trial.m3d.h5");
  PointsData data = test::SamplePoints();
  WritePointsFile(path, data, test::SampleProvenance("mc-triangulate"));
  PointsData read = ReadPointsFile(path);
  ExpectEqual(data, read);
  EXPECT_EQ(read.Points(2).size(), 3);
  EXPECT_EQ(read.Rays(1).size(), 2);
  EXPECT_EQ(read.Rays(2).size(), 3);
  EXPECT_TRUE(std::isnan(read.ray_distance_m[read.Points(2).begin + 1]));
}

TEST(StageRoundTrip, Labels) {
  test::TempDir dir;
  std::string path = dir.File("trial.labels.h5");
  LabelsData data = test::SampleLabels();
  WriteLabelsFile(path, data, test::SampleProvenance("mc-label"));
  LabelsData read = ReadLabelsFile(path);
  ExpectEqual(data, read);
  EXPECT_TRUE(std::isnan(read.Position(0, 0).x()));
  EXPECT_EQ(read.Position(1, 2), data.Position(1, 2));
  EXPECT_EQ(read.Unlabeled(2).size(), 2);
}

TEST(StageRoundTrip, LabelsWithoutTrackingPose) {
  test::TempDir dir;
  std::string path = dir.File("import.labels.h5");
  LabelsData data = test::SampleLabels(3, 2, 0);
  WriteLabelsFile(path, data, test::SampleProvenance("mc-import"));
  LabelsData read = ReadLabelsFile(path);
  ExpectEqual(data, read);
  EXPECT_EQ(read.tracking_dof, 0);
  EXPECT_FALSE(h5::File::Open(path).Exists("/labels/tracking_pose"));
}

TEST(StageRoundTrip, Pose) {
  test::TempDir dir;
  std::string path = dir.File("trial.pose.h5");
  PoseData data = test::SamplePose();
  WritePoseFile(path, data, test::SampleProvenance("mc-solve"));
  PoseData read = ReadPoseFile(path);
  ExpectEqual(data, read);
  EXPECT_EQ(read.Q(1).size(), 9u);
  EXPECT_EQ(read.Q(1)[3], data.q[9 + 3]);
  EXPECT_TRUE(std::isnan(read.Q(4)[0]));
}

TEST(StageRoundTrip, ProvenanceAndTrialInfo) {
  test::TempDir dir;
  std::string path = dir.File("trial.pose.h5");
  Provenance provenance = test::SampleProvenance("mc-solve");
  provenance.created_utc = "ignored";
  WritePoseFile(path, test::SamplePose(), provenance);
  Provenance read = ReadProvenance(path);
  EXPECT_EQ(read.creator, "mc-solve");
  EXPECT_EQ(read.creator_version, "0.1.0");
  EXPECT_EQ(read.command_line, provenance.command_line);
  EXPECT_EQ(read.inputs, provenance.inputs);
  EXPECT_EQ(read.history, provenance.history);
  ASSERT_EQ(read.created_utc.size(), 20u);  // 2024-05-01T12:00:00Z
  EXPECT_EQ(read.created_utc[10], 'T');
  EXPECT_EQ(read.created_utc.back(), 'Z');

  h5::File file = h5::File::Open(path);
  EXPECT_EQ(file.ReadStringAttribute("/", "format"), "mc.pose");
  EXPECT_EQ(file.ReadStringAttribute("/", "format_version"), "1.0");

  TrialInfo trial = ReadTrialInfo(path);
  EXPECT_EQ(trial.frame_rate_hz, 120.0);
  EXPECT_EQ(trial.frame_index, test::SampleTrial(5).frame_index);
  EXPECT_EQ(trial.model_yaml, test::SampleTrial(5).model_yaml);

  // The next stage carries the history forward.
  Provenance next;
  next.creator = "mc-export";
  CarryHistory(read, &next);
  ASSERT_EQ(next.history.size(), 2u);
  EXPECT_EQ(next.history[0], provenance.history[0]);
  EXPECT_EQ(next.history[1],
            "mc-solve 0.1.0 at " + read.created_utc + ": " + provenance.command_line);
}

TEST(StageRoundTrip, ThroughMemoryForStdinAndStdout) {
  CentroidsData data = test::SampleCentroids();
  h5::File out = h5::File::CreateInMemory("-");
  WriteCentroids(out, data, test::SampleProvenance("mc-centroid"));
  std::vector<uint8_t> bytes = out.ToBytes();
  h5::File in = h5::File::OpenFromMemory(bytes, "-");
  ExpectEqual(data, ReadCentroids(in));
  EXPECT_EQ(ReadFileKind(in), FileKind::kCentroids);
  EXPECT_EQ(ReadProvenance(in).creator, "mc-centroid");
}

TEST(StageTruth, WrittenWithEveryKindAndIgnoredByTheStageReaders) {
  test::TempDir dir;
  CentroidsData centroids = test::SampleCentroids(5, 2);
  TruthData centroid_truth = test::SampleTruth(5, centroids.centroids.size(), 0);
  std::string c2d = dir.File("t.c2d.h5");
  WriteCentroidsFile(c2d, centroids, test::SampleProvenance("mc-synth"), &centroid_truth);
  ExpectEqual(centroids, ReadCentroidsFile(c2d));
  std::optional<TruthData> read = ReadTruth(c2d);
  ASSERT_TRUE(read.has_value());
  ExpectEqual(centroid_truth, *read);
  EXPECT_EQ(read->Projections(2, 1).size(), 3);

  PointsData points = test::SamplePoints(5);
  TruthData point_truth = test::SampleTruth(5, 0, points.position.size());
  std::string m3d = dir.File("t.m3d.h5");
  WritePointsFile(m3d, points, test::SampleProvenance("mc-synth"), &point_truth);
  ExpectEqual(points, ReadPointsFile(m3d));
  ExpectEqual(point_truth, *ReadTruth(m3d));

  LabelsData labels = test::SampleLabels(5);
  TruthData pose_truth = test::SampleTruth(5, 0, 0);
  std::string lab = dir.File("t.labels.h5");
  WriteLabelsFile(lab, labels, test::SampleProvenance("mc-synth"), &pose_truth);
  ExpectEqual(labels, ReadLabelsFile(lab));
  ExpectEqual(pose_truth, *ReadTruth(lab));

  PoseData pose = test::SamplePose(5);
  std::string pos = dir.File("t.pose.h5");
  TruthData only_q;
  only_q.num_frames = 5;
  only_q.coordinate_names = {"a.angle"};
  only_q.q = {1, 2, 3, 4, 5};
  WritePoseFile(pos, pose, test::SampleProvenance("mc-synth"), &only_q);
  ExpectEqual(pose, ReadPoseFile(pos));
  ExpectEqual(only_q, *ReadTruth(pos));
  h5::File file = h5::File::Open(pos);
  EXPECT_FALSE(file.Exists("/truth/marker_position"));  // absent members are not written

  // Without a truth there is none.
  std::string plain = dir.File("plain.pose.h5");
  WritePoseFile(plain, pose, test::SampleProvenance("mc-solve"));
  EXPECT_FALSE(ReadTruth(plain).has_value());
}

TEST(StageTruth, StageReadersNeverOpenTheTruth) {
  // A truth that would not even validate does not bother the stage reader.
  test::TempDir dir;
  std::string path = dir.File("t.c2d.h5");
  CentroidsData data = test::SampleCentroids();
  TruthData truth = test::SampleTruth(5, data.centroids.size(), 0, 3);
  WriteCentroidsFile(path, data, test::SampleProvenance("mc-synth"), &truth);
  {
    h5::File file = h5::File::Open(path, h5::File::Mode::kReadWrite);
    file.Delete("/truth/centroid_marker");
    file.WriteString("/truth/centroid_marker", "not numbers");
    file.Delete("/truth/q");
    file.Close();
  }
  ExpectEqual(data, ReadCentroidsFile(path));
  InputError error = test::ExpectInputError([&] { ReadTruth(path); });
  EXPECT_EQ(error.place(), "/truth/centroid_marker");
}

TEST(StageTruth, ReadTruthChecksItAgainstTheFile) {
  test::TempDir dir;
  std::string path = dir.File("t.c2d.h5");
  CentroidsData data = test::SampleCentroids();
  TruthData truth = test::SampleTruth(5, data.centroids.size(), 0, 3);
  WriteCentroidsFile(path, data, test::SampleProvenance("mc-synth"), &truth);
  {
    h5::File file = h5::File::Open(path, h5::File::Mode::kReadWrite);
    file.Delete("/truth/centroid_marker");
    file.WriteDataset<int32_t>("/truth/centroid_marker", std::vector<int32_t>{0, 1}, {2});
    file.Close();
  }
  InputError error = test::ExpectInputError([&] { ReadTruth(path); });
  EXPECT_EQ(error.file(), path);
  EXPECT_EQ(error.place(), "/truth/centroid_marker");
  EXPECT_CONTAINS(error.problem(), "one per centroid");
}

TEST(StageTruth, CopyWithoutTruthKeepsEverythingElse) {
  test::TempDir dir;
  std::string path = dir.File("t.m3d.h5");
  PointsData data = test::SamplePoints();
  TruthData truth = test::SampleTruth(4, 0, data.position.size());
  Provenance provenance = test::SampleProvenance("mc-synth");
  WritePointsFile(path, data, provenance, &truth);
  std::string copy = dir.File("copy.m3d.h5");
  CopyWithoutTruth(path, copy);
  EXPECT_FALSE(ReadTruth(copy).has_value());
  EXPECT_FALSE(h5::File::Open(copy).Exists("/truth"));
  ExpectEqual(data, ReadPointsFile(copy));
  Provenance original = ReadProvenance(path);
  Provenance copied = ReadProvenance(copy);
  EXPECT_EQ(copied.creator, original.creator);
  EXPECT_EQ(copied.created_utc, original.created_utc);
  EXPECT_EQ(copied.inputs, original.inputs);
  EXPECT_EQ(
      h5::File::Open(copy).ListGroup("/"),
      (std::vector<std::string>{"calibration", "camera_ids", "frame_index", "model", "points"}));
  // The original is untouched.
  ExpectEqual(truth, *ReadTruth(path));
}

}  // namespace
}  // namespace mc
