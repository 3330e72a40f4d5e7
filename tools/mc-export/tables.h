#pragma once

// TRC and CSV text of stage data, rows [begin, end) of the file.
//
// Fields holding the separator, a quote or a line end are quoted as RFC 4180
// says (inner quotes doubled). CSV columns, by input kind (the first two always "frame" =
// frame_index and "time_s" = frame_index / frame_rate_hz):
//   mc.pose      <coordinate name> per coordinate (m or rad, as in q),
//                residual_rms_m, residual_max_m, status (kPose* bits)
//   mc.labels    <marker>_x_m, <marker>_y_m, <marker>_z_m per marker
//   mc.points    num_points, then p<i>_x_m, p<i>_y_m, p<i>_z_m for i = 1 .. the
//                most points any exported frame has (empty where a frame has
//                fewer)
//   mc.centroids per camera: <camera>_count, then <camera>_<i>_x_px,
//                <camera>_<i>_y_px for i = 1 .. that camera's most centroids
//   mc.frames    per camera: <camera>_status (0 ok, 1 missing, 2 incomplete),
//                <camera>_device_timestamp_ns, <camera>_host_timestamp_ns

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "formats/stage/centroids_file.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"

namespace mc {

class FramesReader;

// A number for CSV: empty for NaN, else the shortest text that reads back as
// the same double.
std::string CsvNumber(double value);
// The number of fields in the first row of CSV text (quotes respected).
int CsvFieldCount(const std::string& text);

std::string PoseCsv(const PoseData& pose, int64_t begin, int64_t end);
std::string LabelsCsv(const LabelsData& labels, int64_t begin, int64_t end);
std::string PointsCsv(const PointsData& points, int64_t begin, int64_t end);
std::string CentroidsCsv(const CentroidsData& centroids, int64_t begin, int64_t end);
std::string FramesCsv(const FramesReader& frames, int64_t begin, int64_t end);

// OpenSim's TRC (PathFileType 4, X/Y/Z), tab-separated: positions as
// y_up_from_world * p * units_per_meter with the unit's name in the header;
// unseen markers have empty fields. `file_name` goes in the first line.
std::string LabelsTrc(const LabelsData& labels, int64_t begin, int64_t end,
                      const std::string& file_name, const Eigen::Matrix3d& y_up_from_world,
                      double units_per_meter, const std::string& unit_name);

}  // namespace mc
