#include "tools/mc-export/tables.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "formats/stage/frames_file.h"

namespace mc {
namespace {

class Rows {
 public:
  explicit Rows(char separator) : separator_(separator) {}
  // CSV: a field with a comma, a quote or a line end is quoted (RFC 4180:
  // inner quotes doubled), so that any marker or camera name survives. TRC
  // has no quoting: tabs and line ends in a name become '_'.
  void Field(const std::string& text) {
    if (!first_) text_.push_back(separator_);
    first_ = false;
    if (separator_ == '\t') {
      for (char c : text) text_.push_back(c == '\t' || c == '\n' || c == '\r' ? '_' : c);
      return;
    }
    if (text.find_first_of(std::string{separator_, '"', '\n', '\r'}) == std::string::npos) {
      text_ += text;
      return;
    }
    text_.push_back('"');
    for (char c : text) {
      if (c == '"') text_.push_back('"');
      text_.push_back(c);
    }
    text_.push_back('"');
  }
  void Number(double value) { Field(CsvNumber(value)); }
  void Integer(int64_t value) { Field(std::to_string(value)); }
  void End() {
    text_.push_back('\n');
    first_ = true;
  }
  std::string& text() { return text_; }

 private:
  char separator_;
  bool first_ = true;
  std::string text_;
};

void FrameAndTime(const TrialInfo& trial, int64_t t, Rows* rows) {
  rows->Integer(trial.frame_index[t]);
  rows->Number(static_cast<double>(trial.frame_index[t]) / trial.frame_rate_hz);
}

void Header(Rows* rows) {
  rows->Field("frame");
  rows->Field("time_s");
}

}  // namespace

int CsvFieldCount(const std::string& text) {
  int fields = 1;
  bool quoted = false;
  for (char c : text) {
    if (c == '"') quoted = !quoted;
    if (!quoted && c == '\n') break;
    if (!quoted && c == ',') ++fields;
  }
  return fields;
}

std::string CsvNumber(double value) {
  if (std::isnan(value)) return "";
  char buffer[40];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value == 0.0 ? 0.0 : value);
  return std::string(buffer, result.ptr);
}

std::string PoseCsv(const PoseData& pose, int64_t begin, int64_t end) {
  Rows rows(',');
  Header(&rows);
  for (const std::string& name : pose.coordinate_names) rows.Field(name);
  rows.Field("residual_rms_m");
  rows.Field("residual_max_m");
  rows.Field("status");
  rows.End();
  for (int64_t t = begin; t < end; ++t) {
    FrameAndTime(pose.trial, t, &rows);
    for (double v : pose.Q(t)) rows.Number(v);
    rows.Number(pose.residual_rms_m[t]);
    rows.Number(pose.residual_max_m[t]);
    rows.Integer(pose.status[t]);
    rows.End();
  }
  return std::move(rows.text());
}

std::string LabelsCsv(const LabelsData& labels, int64_t begin, int64_t end) {
  Rows rows(',');
  Header(&rows);
  for (const std::string& name : labels.marker_names) {
    for (const char* axis : {"_x_m", "_y_m", "_z_m"}) rows.Field(name + axis);
  }
  rows.End();
  for (int64_t t = begin; t < end; ++t) {
    FrameAndTime(labels.trial, t, &rows);
    for (int m = 0; m < labels.num_markers(); ++m) {
      const Eigen::Vector3d p = labels.Position(t, m);
      for (int i = 0; i < 3; ++i) rows.Number(p[i]);
    }
    rows.End();
  }
  return std::move(rows.text());
}

std::string PointsCsv(const PointsData& points, int64_t begin, int64_t end) {
  int64_t most = 0;
  for (int64_t t = begin; t < end; ++t) most = std::max(most, points.Points(t).size());
  Rows rows(',');
  Header(&rows);
  rows.Field("num_points");
  for (int64_t i = 1; i <= most; ++i) {
    const std::string p = "p" + std::to_string(i);
    for (const char* axis : {"_x_m", "_y_m", "_z_m"}) rows.Field(p + axis);
  }
  rows.End();
  for (int64_t t = begin; t < end; ++t) {
    FrameAndTime(points.trial, t, &rows);
    const IndexRange range = points.Points(t);
    rows.Integer(range.size());
    for (int64_t i = 0; i < most; ++i) {
      for (int k = 0; k < 3; ++k) {
        rows.Number(i < range.size() ? points.position[range.begin + i][k] : NAN);
      }
    }
    rows.End();
  }
  return std::move(rows.text());
}

std::string CentroidsCsv(const CentroidsData& centroids, int64_t begin, int64_t end) {
  const int cameras = centroids.num_cameras();
  std::vector<int64_t> most(cameras, 0);
  for (int64_t t = begin; t < end; ++t) {
    for (int c = 0; c < cameras; ++c) {
      most[c] = std::max(most[c], centroids.Indices(t, c).size());
    }
  }
  Rows rows(',');
  Header(&rows);
  for (int c = 0; c < cameras; ++c) {
    const std::string& id = centroids.camera_ids[c];
    rows.Field(id + "_count");
    for (int64_t i = 1; i <= most[c]; ++i) {
      rows.Field(id + "_" + std::to_string(i) + "_x_px");
      rows.Field(id + "_" + std::to_string(i) + "_y_px");
    }
  }
  rows.End();
  for (int64_t t = begin; t < end; ++t) {
    FrameAndTime(centroids.trial, t, &rows);
    for (int c = 0; c < cameras; ++c) {
      const std::span<const Centroid> range = centroids.Range(t, c);
      rows.Integer(static_cast<int64_t>(range.size()));
      for (int64_t i = 0; i < most[c]; ++i) {
        const bool has = i < static_cast<int64_t>(range.size());
        rows.Number(has ? range[i].x : NAN);
        rows.Number(has ? range[i].y : NAN);
      }
    }
    rows.End();
  }
  return std::move(rows.text());
}

std::string FramesCsv(const FramesReader& frames, int64_t begin, int64_t end) {
  Rows rows(',');
  Header(&rows);
  for (const FrameCameraInfo& camera : frames.cameras()) {
    rows.Field(camera.id + "_status");
    rows.Field(camera.id + "_device_timestamp_ns");
    rows.Field(camera.id + "_host_timestamp_ns");
  }
  rows.End();
  for (int64_t t = begin; t < end; ++t) {
    FrameAndTime(frames.trial(), t, &rows);
    for (int c = 0; c < frames.num_cameras(); ++c) {
      rows.Integer(static_cast<int>(frames.status(t, c)));
      rows.Integer(frames.device_timestamp_ns(t, c));
      rows.Integer(frames.host_timestamp_ns(t, c));
    }
    rows.End();
  }
  return std::move(rows.text());
}

std::string LabelsTrc(const LabelsData& labels, int64_t begin, int64_t end,
                      const std::string& file_name, const Eigen::Matrix3d& y_up_from_world,
                      double units_per_meter, const std::string& unit_name) {
  const int markers = labels.num_markers();
  const int64_t frames = end - begin;
  const std::string rate = CsvNumber(labels.trial.frame_rate_hz);
  const int64_t start = frames > 0 ? labels.trial.frame_index[begin] + 1 : 1;
  Rows rows('\t');
  for (const std::string& field :
       {std::string("PathFileType"), std::string("4"), std::string("(X/Y/Z)"), file_name}) {
    rows.Field(field);
  }
  rows.End();
  for (const char* field : {"DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units",
                            "OrigDataRate", "OrigDataStartFrame", "OrigNumFrames"}) {
    rows.Field(field);
  }
  rows.End();
  rows.Field(rate);
  rows.Field(rate);
  rows.Integer(frames);
  rows.Integer(markers);
  rows.Field(unit_name);
  rows.Field(rate);
  rows.Integer(start);
  rows.Integer(frames);
  rows.End();
  rows.Field("Frame#");
  rows.Field("Time");
  for (int m = 0; m < markers; ++m) {
    rows.Field(labels.marker_names[m]);
    rows.Field("");
    rows.Field("");
  }
  rows.End();
  rows.Field("");
  rows.Field("");
  for (int m = 1; m <= markers; ++m) {
    for (const char* axis : {"X", "Y", "Z"}) rows.Field(axis + std::to_string(m));
  }
  rows.End();
  rows.End();  // OpenSim expects one blank line before the data
  for (int64_t t = begin; t < end; ++t) {
    rows.Integer(labels.trial.frame_index[t] + 1);
    rows.Number(static_cast<double>(labels.trial.frame_index[t]) / labels.trial.frame_rate_hz);
    for (int m = 0; m < markers; ++m) {
      const Eigen::Vector3d p = y_up_from_world * labels.Position(t, m) * units_per_meter;
      for (int i = 0; i < 3; ++i) rows.Number(p[i]);
    }
    rows.End();
  }
  return std::move(rows.text());
}

}  // namespace mc
