#pragma once

// The per-frame core of mc-triangulate: centroids of one frame in, unlabeled
// 3D points out (tools/mc-triangulate/README.md describes the method).
//
// A TriangulationRig is the immutable part (cameras, camera pairs, limits);
// a TriangulationWorkspace is the per-worker scratch memory, so that
// TriangulateFrame allocates nothing once the workspace has grown to the
// largest frame seen (Pinocchio's Model / Data split).

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "core/geometry/camera.h"
#include "formats/stage/centroids_file.h"

namespace mc {

// How candidate pairs of rays are found.
enum class PairSearch {
  // Per camera pair, rays sorted by the angle of their epipolar plane about the
  // baseline: a ray meets only rays of the other camera in a narrow band of
  // that angle. Rays that already belong to a well-supported candidate seed no
  // further pairs. About linear in the number of rays.
  kEpipolar,
  // Every pair of rays of different cameras is tested (quadratic): the
  // baseline of the benchmark. The acceptance is the same.
  kBruteForce,
};

// The limits of the reconstruction (TriangulateOptions converts its units).
struct TriangulationParams {
  int min_cameras = 2;             // rays (one per camera) a point needs
  double ray_tolerance_m = 0.005;  // a ray joins a point passing this close to it
  double max_residual_px = 0.75;   // largest reprojection error of a ray of a point
  // Per camera (rig order), a tighter limit than max_residual_px for that
  // camera's rays (TriangulateOptions derives it from the camera's noise);
  // empty: max_residual_px for every camera.
  std::vector<double> camera_max_residual_px;
  double max_residual_m = 0;         // largest distance of a ray to its point; 0: ray_tolerance_m
  double min_ray_angle_rad = 0.035;  // seed rays of a point meet at least this steeply (2 deg)
  bool has_volume = false;           // points outside [volume_min, volume_max] are dropped
  Eigen::Vector3d volume_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d volume_max = Eigen::Vector3d::Zero();
  PairSearch pair_search = PairSearch::kEpipolar;
  // With a volume, points are searched for up to this far beyond it: there
  // they compete for rays and explain ghosts like any other point (a marker
  // just outside would otherwise leave rays that pair into ghosts inside),
  // and are then dropped and counted. The rays no point took are searched
  // once more without any bound, to count what lies farther out.
  double search_margin_m = 0.5;
  // Whether that second search runs (it changes no point: off where only
  // the points matter, as in the noise estimate).
  bool count_farther_out = true;

  // The distance limit in force at the refined point.
  double ResidualLimitM() const { return max_residual_m > 0 ? max_residual_m : ray_tolerance_m; }
  // The reprojection limit in force for camera c's rays.
  double ResidualLimitPx(int c) const {
    return camera_max_residual_px.empty() ? max_residual_px : camera_max_residual_px[c];
  }
};

// One undistorted centroid: the ray from its camera's centre through it, and
// what the refinement needs to measure reprojection errors in pixels.
struct RayObservation {
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // world frame, unit length
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();  // undistorted x/z, y/z
  // d pixel / d normalized at the centroid (focal lengths times the
  // distortion's Jacobian): maps a small normalized error to pixels.
  Eigen::Matrix2d pixel_from_normalized = Eigen::Matrix2d::Identity();
  // The reprojection error (px, linearized at the centroid) of a world point
  // X is (error_from_world * X - error_offset) / depth(X), depth along the
  // camera's optical axis: pixel_from_normalized * [I | -normalized] times
  // the camera's rotation, and that map applied to the camera centre.
  Eigen::Matrix<double, 2, 3> error_from_world = Eigen::Matrix<double, 2, 3>::Zero();
  Eigen::Vector2d error_offset = Eigen::Vector2d::Zero();
  double entry_m = 0;    // where the ray enters the volume (grown by the
  double exit_m = 0;     // tolerance), metres along it from the centre
  double radius_px = 0;  // the blob's equivalent radius (0: not known)
  int camera = -1;       // index into the rig's cameras
  int centroid = -1;     // index within its camera-frame's centroids
};

// A centroid undistorted once for every pass over its frame (the noise
// estimate's and the one that writes, the search farther out).
struct UndistortedCentroid {
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();    // undistorted x/z, y/z
  Eigen::Matrix2d jacobian = Eigen::Matrix2d::Identity();  // d distorted / d normalized
  bool valid = false;                                      // false: undistortion failed
};

// The immutable part: cameras in the order of the centroids, with their
// rotations expanded, and every pair of cameras with its baseline frame.
class TriangulationRig {
 public:
  // `cameras` in the order of the centroids file's cameras. Validates
  // `params` with MC_CHECK (TriangulateOptions::Validate reports them to
  // users first).
  TriangulationRig(std::vector<Camera> cameras, const TriangulationParams& params);

  struct CameraData {
    Camera camera;
    Eigen::Matrix3d camera_from_world = Eigen::Matrix3d::Identity();  // rotation
    Eigen::Matrix3d world_from_camera = Eigen::Matrix3d::Identity();
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // optical axis in the world
    double axis_dot_center = 0;                       // depth(X) = axis . X - this
    // Undistortion's starting values: the undistorted point at a grid of
    // distorted normalized points over the image (row-major, table_n^2, NaN
    // where undistortion fails), interpolated bilinearly, then polished by
    // Newton steps. fold_radius2: squared normalized radius where the
    // distortion folds over (infinity when it never does).
    int table_n = 0;
    double table_x0 = 0, table_y0 = 0, table_inverse_step_x = 0, table_inverse_step_y = 0;
    std::vector<Eigen::Vector2d> table;
    double fold_radius2 = 0;
  };
  struct PairData {
    int a = -1, b = -1;
    // The epipolar plane of a ray d (through both centres) has the normal
    // baseline x d; its angle about the baseline is that of
    // (d . plane_u, d . plane_v).
    Eigen::Vector3d plane_u = Eigen::Vector3d::Zero();
    Eigen::Vector3d plane_v = Eigen::Vector3d::Zero();
  };

  const TriangulationParams& params() const { return params_; }
  int num_cameras() const { return static_cast<int>(cameras_.size()); }
  const CameraData& camera(int c) const { return cameras_[c]; }
  const std::vector<PairData>& pairs() const { return pairs_; }
  // The box the search covers: the volume grown by params.search_margin_m.
  const Eigen::Vector3d& search_min() const { return search_min_; }
  const Eigen::Vector3d& search_max() const { return search_max_; }

  // The observation of centroid (x, y) of camera `c` (a blob of radius
  // `radius_px`, 0 when not known); false when its undistortion fails or,
  // with `clip_to_volume`, its ray misses the search box (grown by the
  // tolerance). Without it the ray reaches from near the camera to infinity.
  bool MakeRay(int c, double x, double y, double radius_px, int centroid, RayObservation* ray,
               bool clip_to_volume = true) const;
  // MakeRay in two steps, the same bits: the undistortion of centroid (x, y)
  // of camera `c` (false, and `undistorted->valid` false, when it fails), and
  // the ray from it.
  bool UndistortCentroid(int c, double x, double y, UndistortedCentroid* undistorted) const;
  bool MakeRay(int c, const UndistortedCentroid& undistorted, double radius_px, int centroid,
               RayObservation* ray, bool clip_to_volume = true) const;

 private:
  TriangulationParams params_;
  Eigen::Vector3d search_min_ = Eigen::Vector3d::Zero(), search_max_ = Eigen::Vector3d::Zero();
  std::vector<CameraData> cameras_;
  std::vector<PairData> pairs_;
};

// One reconstructed point of a frame; its rays are
// FramePoints::rays[ray_begin, ray_begin + ray_count).
struct TriangulatedPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, world frame
  double residual_px = 0;                              // RMS reprojection error of its rays
  double ray_distance_m = 0;                           // RMS distance of its rays to it
  int ray_begin = 0;
  int ray_count = 0;
};

struct RayRef {
  int camera = -1;        // index into the rig's cameras
  int centroid = -1;      // index within that camera-frame's centroids
  float residual_px = 0;  // its reprojection error at the point
};

// What TriangulateFrame counts, for summaries and the benchmark.
struct FrameCounts {
  int64_t rays = 0;        // centroids that became rays
  int64_t pair_tests = 0;  // exact closest-point tests of two rays
  int64_t candidates = 0;  // virtual markers that gathered enough rays
  // Points dropped outside the volume: found again, after the points inside
  // took their rays, among the rays left (the volume not bounding the
  // search), with at least kOutsideMinRays rays.
  int64_t outside_volume = 0;
  int64_t ghosts_dropped = 0;  // accepted points all of whose rays others explain better
  int64_t points = 0;

  void Add(const FrameCounts& o) {
    rays += o.rays;
    pair_tests += o.pair_tests;
    candidates += o.candidates;
    outside_volume += o.outside_volume;
    ghosts_dropped += o.ghosts_dropped;
    points += o.points;
  }
};

// Rays a point outside the volume needs to be counted as dropped (two rays
// of stray blobs meet by chance too often to count).
inline constexpr int kOutsideMinRays = 3;

struct FramePoints {
  std::vector<TriangulatedPoint> points;
  std::vector<RayRef> rays;
  // Where the points dropped outside the volume lay (counts.outside_volume).
  std::vector<Eigen::Vector3d> outside;
  FrameCounts counts;
};

// Scratch memory of one worker, sized by the largest frame it has seen. Its
// members are the internals of TriangulateFrame: treat it as opaque.
struct TriangulationWorkspace {
  struct Candidate {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    double residual_px = 0;              // RMS
    double ray_distance_m = 0;           // RMS
    int ray_begin = 0, ray_count = 0;    // into candidate_rays
    int near_begin = 0, near_count = 0;  // into near_rays: rays near it it did not take
  };
  // Per camera a uniform grid over its rays' normalized coordinates (CSR).
  struct Grid {
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // bounds of the rays
    double inverse_cell_x = 1, inverse_cell_y = 1;
    int nx = 0, ny = 0;
    int cell_begin = 0;        // its nx * ny + 1 offsets start at cells[cell_begin]
    double max_radius_px = 0;  // largest blob radius of its rays
    double stretch = 1;        // bound of sqrt(1 + |n|^2) near its rays
  };

  std::vector<RayObservation> rays;
  std::vector<Eigen::Vector3d> directions;  // per ray: its direction, packed for the searches
  std::vector<int> camera_begin;            // C + 1 offsets into rays
  std::vector<Grid> grids;
  std::vector<int> cells;         // per camera nx * ny + 1 offsets into cell_rays
  std::vector<int> cell_rays;     // ray indices, cell by cell
  std::vector<int> cell_fill;     // scratch of the grid build
  std::vector<uint8_t> seeded;    // per ray: in a candidate of >= 3 rays (seeds no pairs)
  std::vector<int> candidate_of;  // per ray: the first candidate holding it, or -1
  std::vector<int> claimed_by;    // per ray: the accepted point holding it, or -1
  std::vector<int> explained_by;  // per ray: most rays of an accepted point it passes near
  std::vector<std::pair<float, int>> sorted;  // (pseudo-angle, ray) of one camera
  std::vector<Candidate> candidates;
  std::vector<int> candidate_rays;
  std::vector<float> candidate_residuals;  // px, parallel to candidate_rays
  std::vector<int> near_rays;
  // A ray within twice the tolerance of a virtual marker: its camera, and its
  // squared distance to the point GatherWide was called at, which the first
  // PickFromWide at that point reuses.
  struct WideRay {
    int ray = -1;
    int camera = -1;
    double distance2 = 0;
  };
  std::vector<WideRay> wide;  // GatherWide's rays, camera by camera
  int wide_count = 0;         // used entries of wide (sized to the frame's rays)
  std::vector<int> gathered, near, dropped, kept;  // scratch sets of one candidate
  std::vector<double> marker_radius;               // scratch of the ghost test
  std::vector<const RayObservation*> ray_pointers;
  std::vector<double> residual_px, residual_m;
  std::vector<int> heap;            // candidates by quality
  std::vector<int> accepted;        // candidate per accepted point
  std::vector<int> centroid_begin;  // C + 1 offsets into taken
  std::vector<uint8_t> taken;       // per centroid of the frame: a point holds it
};

// The first round of every virtual marker of one frame: the rays gathered
// around it and the point refined on them, which no residual limit enters
// (tools/mc-triangulate/README.md, "The writing pass replays the noise
// pass's virtual markers"). A pass over the frame records it (the noise
// estimate's), and a later pass over the same frame on a rig of the same
// cameras, tolerance, min_cameras and search box but other residual limits
// (the one that writes) replays it instead of gathering and refining again:
// the same bits. Keyed by the pair of rays that placed the virtual marker.
// Written once per frame (it grows as it is written); replaying allocates
// nothing.
struct VirtualMarkerRecord {
  struct Entry {
    int ray_a = -1, ray_b = -1;          // the pair, indices into the frame's rays
    int wide_begin = 0, wide_count = 0;  // into wide
    int set_begin = 0, set_count = 0;    // into rays / residual_px / residual_m
    bool refined = false;                // enough rays, and the refinement succeeded
    Eigen::Vector3d position = Eigen::Vector3d::Zero();  // refined
  };
  int num_rays = -1;  // the frame's rays when recorded (-1: nothing recorded)
  // The recording rig's limits that the first round depends on (a replay
  // checks them against its own).
  double ray_tolerance_m = 0;
  int min_cameras = 0;
  bool has_volume = false;
  Eigen::Vector3d search_min = Eigen::Vector3d::Zero(), search_max = Eigen::Vector3d::Zero();
  std::vector<Entry> entries;  // sorted by (ray_a, ray_b) once the frame is done
  std::vector<TriangulationWorkspace::WideRay> wide;
  std::vector<int> rays;
  std::vector<double> residual_px, residual_m;

  void Clear() {
    num_rays = -1;
    entries.clear();
    wide.clear();
    rays.clear();
    residual_px.clear();
    residual_m.clear();
  }
};

// Reconstructs the points of one frame. `centroids[c]` are camera c's
// centroids (empty for a missing camera-frame); centroids.size() equals the
// rig's camera count. Deterministic: the same input gives the same points in
// the same order. `out` is overwritten.
void TriangulateFrame(const TriangulationRig& rig,
                      std::span<const std::span<const Centroid>> centroids,
                      TriangulationWorkspace* workspace, FramePoints* out);
// The same from the frame's centroids undistorted beforehand:
// `undistorted[c][k]` is UndistortCentroid's of centroids[c][k] on a rig of
// the same cameras (the points are then the same bits).
void TriangulateFrame(const TriangulationRig& rig,
                      std::span<const std::span<const Centroid>> centroids,
                      std::span<const std::span<const UndistortedCentroid>> undistorted,
                      TriangulationWorkspace* workspace, FramePoints* out);
// The same, writing the frame's virtual markers into `record` (when not null)
// or taking them from `replay` (when not null: a record of this frame from a
// rig of the same cameras, tolerance, min_cameras and volume, whatever its
// residual limits; the points are then the same bits).
void TriangulateFrame(const TriangulationRig& rig,
                      std::span<const std::span<const Centroid>> centroids,
                      std::span<const std::span<const UndistortedCentroid>> undistorted,
                      TriangulationWorkspace* workspace, FramePoints* out,
                      VirtualMarkerRecord* record, const VirtualMarkerRecord* replay);

// Least-squares refinement of a point on the reprojection errors (px) of
// `count` rays, Gauss-Newton from `point`. The errors are linearized in the
// normalized image plane at each centroid (pixel_from_normalized), which is
// exact to second order in the error (~1e-5 px for errors below 1 px). Fills
// residual_px[k] and distance_m[k] per ray when given. Returns false when
// the point is not determined (rays parallel, a point behind a camera).
bool RefinePoint(const TriangulationRig& rig, const RayObservation* const* rays, int count,
                 Eigen::Vector3d* point, double* residual_px = nullptr,
                 double* distance_m = nullptr);

// The reprojection error (px) of `ray` at `point`, linearized as in
// RefinePoint; infinity for a point behind the camera.
double ReprojectionErrorPx(const TriangulationRig& rig, const RayObservation& ray,
                           const Eigen::Vector3d& point);

}  // namespace mc
