#pragma once

// C3D files (https://www.c3d.org): the header, the parameter section and the
// 3D point data. Analog data are skipped (their size is accounted for).
//
// Reading handles the three processor types (84 Intel, 85 DEC, 86 SGI/MIPS),
// int16 storage (times |POINT:SCALE|) and float storage (negative scale),
// POINT:LABELS continued in LABELS2, LABELS3, ..., a first frame other than 1,
// and these writer defects: a parameter block count too small (parameters are
// read on up to the data), POINT:DATA_START missing or 0 (the header's data
// block pointer is used), POINT:RATE missing (the header's rate), POINT:SCALE
// missing (the header's scale), POINT:USED disagreeing with the header (the
// header wins: it defines the data layout), fewer labels than points (the rest
// are named POINT<n>). Each fallback adds a line to C3dFile::warnings.
// Anything that would read past the end of the file or of a parameter throws
// InputError naming the byte, the parameter or the frame (except, with
// C3dReadOptions::allow_truncated, point data cut short after whole frames).

#include <cstdint>
#include <string>
#include <vector>

namespace mc {

enum class C3dProcessor { kIntel = 84, kDec = 85, kMips = 86 };

// What a point is, from POINT:ANGLES/FORCES/MOMENTS/POWERS/SCALARS/REACTIONS
// (Vicon's per-type label lists) and from names (model outputs of Plug-in Gait:
// segment axes XXXO/XXXA/XXXL/XXXP, joint centres *JC, centres of mass).
enum class C3dPointKind { kMarker, kUnlabeled, kAngle, kForce, kMoment, kPower, kScalar, kVirtual };
const char* ToString(C3dPointKind kind);

struct C3dParameter {
  std::string group;  // upper case, as in the file
  std::string name;
  std::string description;
  int type = 0;               // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;      // as in the file (first dimension varies fastest)
  std::vector<uint8_t> raw;   // the data bytes as stored (char and byte data)
  std::vector<int> ints;      // type 1 (signed bytes) and 2 (int16), converted
  std::vector<float> floats;  // type 4, converted to IEEE
  int64_t byte_offset = 0;    // 0-based offset of the parameter's record in the file

  int64_t NumValues() const;
  // A char parameter as strings: dims[0] characters each, trailing spaces and
  // NULs removed; a 1-D char parameter is one string.
  std::vector<std::string> Strings() const;
  // Numbers of any numeric type; int16 values as unsigned when `unsigned16`.
  std::vector<double> Numbers(bool unsigned16 = false) const;
};

struct C3dFile {
  // Header (block 1).
  int parameter_block = 0;  // 1-based block number of the parameter section
  C3dProcessor processor = C3dProcessor::kIntel;
  int header_num_points = 0;
  int header_analog_per_frame = 0;  // analog values per 3D frame (all channels)
  int first_frame = 1;              // 1-based frame number of the first frame
  int last_frame = 0;
  float header_scale = 0;
  int header_data_start = 0;  // 1-based block of the data
  float header_rate = 0;

  std::vector<C3dParameter> parameters;

  // The point data as read (after the fallbacks above).
  int num_points = 0;
  int num_frames = 0;
  double frame_rate_hz = 0;
  double scale = 0;  // POINT:SCALE (negative: float storage)
  bool float_storage = false;
  int data_start = 0;        // 1-based block where the data begin
  std::string units = "mm";  // POINT:UNITS
  double meters_per_unit = 1e-3;
  std::vector<std::string> labels;        // num_points, trimmed
  std::vector<std::string> descriptions;  // num_points (may be empty strings)
  std::vector<C3dPointKind> kinds;        // num_points
  // num_frames * num_points * 3, in the file's units (POINT:UNITS), int16
  // values already multiplied by |scale|; NaN where the point is missing
  // (negative residual word; with zero_is_missing also exactly 0,0,0).
  std::vector<double> position;
  std::vector<float> residual;  // num_frames * num_points, in file units; -1 when missing
  std::vector<std::string> warnings;

  const C3dParameter* Find(const std::string& group, const std::string& name) const;
  double X(int frame, int point, int axis) const {
    return position[(static_cast<int64_t>(frame) * num_points + point) * 3 + axis];
  }
};

struct C3dReadOptions {
  // Treat points at exactly (0, 0, 0) as missing (some writers mark gaps so).
  bool zero_is_missing = true;
  // A file that ends inside its point data (a damaged recording): read the
  // complete frames, with a warning saying how many are missing, instead of
  // refusing it. A file without one complete frame is refused either way.
  bool allow_truncated = false;
};

// Reads a whole file; throws InputError (file, "byte N" / "parameter G:N" /
// "frame F", problem, remedy) on anything malformed or truncated.
C3dFile ReadC3dFile(const std::string& path, const C3dReadOptions& options = {});
C3dFile ParseC3d(const std::vector<uint8_t>& bytes, const std::string& source_name,
                 const C3dReadOptions& options = {});

// What the writer writes: Intel processor type, float storage (POINT:SCALE
// -1), POINT:USED/FRAMES/DATA_START/SCALE/RATE/UNITS ("mm")/LABELS (LABELS2,
// ... beyond 255 points), ANALOG:USED 0 and RATE, TRIAL:ACTUAL_START_FIELD
// and ACTUAL_END_FIELD. Positions are metres (NaN = missing, written with
// residual -1 and zero coordinates). A marker at exactly 0,0,0 reads back as
// missing unless C3dReadOptions::zero_is_missing is off.
struct C3dWriteData {
  std::vector<std::string> labels;  // M, unique, non-empty, printable ASCII
  int num_frames = 0;
  double frame_rate_hz = 0;
  int first_frame = 1;             // 1-based frame number of the first frame
  std::vector<double> position_m;  // num_frames * M * 3, metres; NaN = missing
};

// The file layout the writer produces: block 1 header, parameter section at
// block 2 (kC3dParameterBlock), data at the returned DATA_START block.
inline constexpr int kC3dParameterBlock = 2;

// Bytes of a C3D file (Intel, float) holding `data`.
std::vector<uint8_t> C3dBytes(const C3dWriteData& data);
// Writes C3dBytes(data) atomically to `path`.
void WriteC3dFile(const std::string& path, const C3dWriteData& data);

}  // namespace mc
