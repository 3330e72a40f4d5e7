#pragma once

// TRC marker trajectory files (Motion Analysis; OpenSim's marker format):
// tab-separated text, five header lines, then one row per frame:
//
//   PathFileType  4  (X/Y/Z)  name.trc
//   DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame
//   OrigNumFrames 100  100  5  3  mm  100  1  5 Frame#  Time  marker1 (2 empty)  marker2 ... (2
//   empty)  X1  Y1  Z1  X2  Y2  Z2 ... 1  0.01  x y z  x y z ...
//
// Reading: the marker names are the non-empty fields after "Time" (writers
// differ in how many empty fields they put between them); the values of a row
// are the fields after its frame number and time, in marker order. A missing
// coordinate is a blank field, NaN in any case (with spaces around it), or a
// marker at exactly 0,0,0 (with zero_is_missing); a row with fewer fields than
// markers has its last markers missing. NumFrames disagreeing with the rows is
// a warning (the rows win). Units: mm, cm, m, in. Rows whose frame numbers do
// not increase, non-numbers, or a number of values that is not a multiple of
// 3 are errors naming the line and column; values beyond the named markers
// are kept as unnamed points (with a warning).

#include <cstdint>
#include <string>
#include <vector>

namespace mc {

struct TrcFile {
  double data_rate_hz = 0;
  double camera_rate_hz = 0;
  int header_num_frames = 0;
  int header_num_markers = 0;
  std::string units;  // as in the file
  double meters_per_unit = 1e-3;
  std::vector<std::string> marker_names;  // M
  std::vector<int64_t> frame_numbers;     // T, as in the file's Frame# column
  std::vector<double> times_s;            // T, the Time column
  std::vector<double> position;           // T*M*3 in the file's units; NaN when missing
  // Values beyond the named markers (rows longer than line 4's names), as
  // points without a name: frame t owns points unnamed_offsets[t] to
  // unnamed_offsets[t + 1] - 1 of unnamed_position (x y z each, file units;
  // missing ones are left out).
  std::vector<int64_t> unnamed_offsets = {0};  // T + 1
  std::vector<double> unnamed_position;
  std::vector<std::string> warnings;

  int num_frames() const { return static_cast<int>(frame_numbers.size()); }
  int num_markers() const { return static_cast<int>(marker_names.size()); }
  double X(int frame, int marker, int axis) const {
    return position[(static_cast<int64_t>(frame) * num_markers() + marker) * 3 + axis];
  }
};

struct TrcReadOptions {
  bool zero_is_missing = true;  // a marker at exactly (0, 0, 0) is missing
};

// Throws InputError(file, "line N" or "line N, column C", problem, remedy).
TrcFile ReadTrcFile(const std::string& path, const TrcReadOptions& options = {});
TrcFile ParseTrc(const std::string& text, const std::string& source_name,
                 const TrcReadOptions& options = {});

// What the writer writes: units mm, every value in its shortest decimal form
// that reads back as the same double, missing markers as blank fields
// (OpenSim's convention), Frame# = first_frame, first_frame + 1, ...
struct TrcWriteData {
  std::vector<std::string> marker_names;  // M, non-empty, no tabs or newlines
  int num_frames = 0;
  double frame_rate_hz = 0;
  int64_t first_frame = 1;
  // num_frames * M * 3, metres, written in this frame as they are (rotate a
  // Z-up world to OpenSim's Y-up first where wanted); NaN = missing.
  std::vector<double> position_m;
  std::string file_name = "trial.trc";  // the header's name field
};

std::string TrcText(const TrcWriteData& data);
// Writes TrcText(data) atomically.
void WriteTrcFile(const std::string& path, const TrcWriteData& data);

}  // namespace mc
