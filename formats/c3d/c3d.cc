#include "formats/c3d/c3d.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <set>

#include "core/util/atomic_file.h"
#include "core/util/error.h"

namespace mc {
namespace {

constexpr int64_t kBlock = 512;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string Trim(const std::string& s) {
  size_t begin = 0;
  size_t end = s.size();
  auto blank = [](char c) { return c == ' ' || c == '\0' || c == '\t' || c == '\r' || c == '\n'; };
  while (begin < end && blank(s[begin])) ++begin;
  while (end > begin && blank(s[end - 1])) --end;
  return s.substr(begin, end - begin);
}

std::string Byte(int64_t offset) { return "byte " + std::to_string(offset + 1); }

// Bounds-checked reads of the file's bytes in its processor's byte order and
// float format.
class Reader {
 public:
  Reader(const std::vector<uint8_t>& bytes, std::string source)
      : bytes_(bytes), source_(std::move(source)) {}

  void set_processor(C3dProcessor p) { processor_ = p; }
  int64_t size() const { return static_cast<int64_t>(bytes_.size()); }
  const std::string& source() const { return source_; }

  void Need(int64_t offset, int64_t n, const std::string& what) const {
    if (offset < 0 || n < 0 || offset + n > size()) {
      throw InputError(source_, Byte(std::min(offset, size())),
                       "the file ends inside " + what + " (needs bytes " +
                           std::to_string(offset + 1) + " to " + std::to_string(offset + n) +
                           ", the file has " + std::to_string(size()) + ")",
                       "the file is truncated or damaged; export it again");
    }
  }
  uint8_t U8(int64_t offset, const char* what) const {
    Need(offset, 1, what);
    return bytes_[offset];
  }
  int8_t I8(int64_t offset, const char* what) const {
    return static_cast<int8_t>(U8(offset, what));
  }
  uint16_t U16(int64_t offset, const char* what) const {
    Need(offset, 2, what);
    return U16Unchecked(offset);
  }
  int16_t I16(int64_t offset, const char* what) const {
    return static_cast<int16_t>(U16(offset, what));
  }
  float F32(int64_t offset, const char* what) const {
    Need(offset, 4, what);
    return F32Unchecked(offset);
  }

  uint16_t U16Unchecked(int64_t o) const {
    if (processor_ == C3dProcessor::kMips)
      return static_cast<uint16_t>(bytes_[o] << 8 | bytes_[o + 1]);
    return static_cast<uint16_t>(bytes_[o] | bytes_[o + 1] << 8);
  }
  float F32Unchecked(int64_t o) const {
    const uint8_t* b = &bytes_[o];
    uint32_t bits = 0;
    switch (processor_) {
      case C3dProcessor::kIntel:
        bits = uint32_t{b[0]} | uint32_t{b[1]} << 8 | uint32_t{b[2]} << 16 | uint32_t{b[3]} << 24;
        return std::bit_cast<float>(bits);
      case C3dProcessor::kMips:
        bits = uint32_t{b[3]} | uint32_t{b[2]} << 8 | uint32_t{b[1]} << 16 | uint32_t{b[0]} << 24;
        return std::bit_cast<float>(bits);
      case C3dProcessor::kDec: {
        // VAX F_floating: two little-endian 16-bit words, the high word first;
        // exponent bias 128 and the hidden bit at 0.1 (binary), so the same
        // bits read as IEEE are 4 times the value. Exponent 0 is zero.
        bits = uint32_t{b[2]} | uint32_t{b[3]} << 8 | uint32_t{b[0]} << 16 | uint32_t{b[1]} << 24;
        const uint32_t exponent = (bits >> 23) & 0xff;
        if (exponent == 0) return 0.0f;
        if (exponent > 2) return std::bit_cast<float>(bits - (2u << 23));
        return std::bit_cast<float>(bits) / 4.0f;
      }
    }
    return 0.0f;
  }

 private:
  const std::vector<uint8_t>& bytes_;
  std::string source_;
  C3dProcessor processor_ = C3dProcessor::kIntel;
};

// Returns the end of the last record read.
int64_t ParseParameters(const Reader& in, int64_t section_begin, int64_t section_end,
                        C3dFile* file) {
  int64_t reached = section_begin + 4;
  std::map<int, std::string> groups;
  struct Pending {
    int group_id;
    C3dParameter parameter;
  };
  std::vector<Pending> pending;
  int64_t p = section_begin + 4;
  while (p + 2 <= section_end) {
    const int name_length = std::abs(in.I8(p, "a parameter record"));
    const int id = in.I8(p + 1, "a parameter record");
    if (name_length == 0 || id == 0) break;
    in.Need(p + 2, name_length + 2, "a parameter record's name");
    if (p + 4 + name_length > section_end) {
      throw InputError(in.source(), Byte(p), "a parameter record runs past the parameter section",
                       "the parameter section is damaged; export the file again");
    }
    std::string name;
    for (int i = 0; i < name_length; ++i) name.push_back(static_cast<char>(in.U8(p + 2 + i, "")));
    name = Upper(Trim(name));
    const int64_t offset_at = p + 2 + name_length;
    const int offset = in.I16(offset_at, "a parameter record");
    const int64_t next = offset == 0 ? section_end : offset_at + offset;
    if (offset < 0) {
      throw InputError(in.source(), Byte(offset_at),
                       "parameter record '" + name + "' points backwards (offset " +
                           std::to_string(offset) + ")",
                       "the parameter section is damaged; export the file again");
    }
    const int64_t record_end = std::min(next, section_end);
    int64_t q = offset_at + 2;
    auto need = [&](int64_t n, const std::string& what) {
      if (q + n > record_end && q + n > section_end) {
        throw InputError(in.source(),
                         id < 0 ? Byte(p) : "parameter " + std::to_string(id) + ":" + name,
                         what + " runs past the end of the parameter section",
                         "the parameter section is damaged; export the file again");
      }
      in.Need(q, n, what);
    };
    if (id < 0) {
      std::string description;
      if (q < record_end) {
        const int length = in.U8(q, "a group description");
        ++q;
        if (q + length <= record_end) {
          for (int i = 0; i < length; ++i)
            description.push_back(static_cast<char>(in.U8(q + i, "")));
        }
      }
      groups[-id] = name;
    } else {
      Pending item{id, {}};
      C3dParameter& parameter = item.parameter;
      parameter.name = name;
      parameter.byte_offset = p;
      need(2, "parameter " + name + "'s type");
      parameter.type = in.I8(q, "a parameter type");
      const int num_dims = in.U8(q + 1, "a parameter's dimensions");
      q += 2;
      if (parameter.type != -1 && parameter.type != 1 && parameter.type != 2 &&
          parameter.type != 4) {
        throw InputError(in.source(), "parameter " + name,
                         "unknown element type " + std::to_string(parameter.type) +
                             " (C3D has -1 char, 1 byte, 2 int16, 4 float)",
                         "the parameter section is damaged; export the file again");
      }
      need(num_dims, "parameter " + name + "'s dimensions");
      int64_t count = 1;
      for (int d = 0; d < num_dims; ++d) {
        parameter.dims.push_back(in.U8(q + d, ""));
        count *= parameter.dims.back();
        // More values than the file has bytes: need() below refuses it; stop
        // the product before it overflows.
        count = std::min<int64_t>(count, in.size() + 1);
      }
      q += num_dims;
      const int64_t data_bytes = count * std::abs(parameter.type);
      need(data_bytes, "parameter " + name + "'s data");
      for (int64_t i = 0; i < count; ++i) {
        const int64_t at = q + i * std::abs(parameter.type);
        switch (parameter.type) {
          case -1:
            parameter.raw.push_back(in.U8(at, ""));
            break;
          case 1:
            parameter.raw.push_back(in.U8(at, ""));
            parameter.ints.push_back(in.I8(at, ""));
            break;
          case 2:
            parameter.ints.push_back(in.I16(at, ""));
            break;
          default:
            parameter.floats.push_back(in.F32(at, ""));
            break;
        }
      }
      q += data_bytes;
      // The description is optional in practice (sample13 has zero-length
      // ones, some writers end the record before it).
      if (q < record_end) {
        const int length = in.U8(q, "a parameter description");
        ++q;
        if (q + length <= record_end) {
          for (int i = 0; i < length; ++i) {
            parameter.description.push_back(static_cast<char>(in.U8(q + i, "")));
          }
          parameter.description = Trim(parameter.description);
        }
      }
      pending.push_back(std::move(item));
    }
    reached = std::max(reached, q);
    if (offset == 0) break;
    p = next;
  }
  for (Pending& item : pending) {
    auto it = groups.find(item.group_id);
    if (it == groups.end()) {
      file->warnings.push_back("parameter " + item.parameter.name + " belongs to group id " +
                               std::to_string(item.group_id) +
                               ", which the file does not define; it is ignored");
      continue;
    }
    item.parameter.group = it->second;
    file->parameters.push_back(std::move(item.parameter));
  }
  return reached;
}

int64_t ParamInt(const C3dParameter* p, int64_t fallback, bool unsigned16 = true) {
  if (p == nullptr) return fallback;
  const std::vector<double> v = p->Numbers(unsigned16);
  if (v.empty() || !std::isfinite(v[0])) return fallback;
  return static_cast<int64_t>(std::llround(v[0]));
}

// Unit names seen in C3D files and their length in metres.
bool MetersPerUnit(const std::string& units, double* meters) {
  const std::string u = Upper(Trim(units));
  if (u == "MM")
    *meters = 1e-3;
  else if (u == "CM")
    *meters = 1e-2;
  else if (u == "DM")
    *meters = 1e-1;
  else if (u == "M")
    *meters = 1.0;
  else if (u == "IN" || u == "INCH" || u == "INCHES")
    *meters = 0.0254;
  else if (u == "FT" || u == "FEET")
    *meters = 0.3048;
  else
    return false;
  return true;
}

void ClassifyPoints(C3dFile* file) {
  file->kinds.assign(file->num_points, C3dPointKind::kMarker);
  std::map<std::string, C3dPointKind> by_label;
  const std::pair<const char*, C3dPointKind> lists[] = {
      {"ANGLES", C3dPointKind::kAngle},   {"FORCES", C3dPointKind::kForce},
      {"MOMENTS", C3dPointKind::kMoment}, {"POWERS", C3dPointKind::kPower},
      {"SCALARS", C3dPointKind::kScalar}, {"REACTIONS", C3dPointKind::kForce}};
  for (const auto& [name, kind] : lists) {
    if (const C3dParameter* p = file->Find("POINT", name); p != nullptr && p->type == -1) {
      for (const std::string& label : p->Strings()) {
        if (!label.empty()) by_label[label] = kind;
      }
    }
  }
  std::set<std::string> names(file->labels.begin(), file->labels.end());
  for (int i = 0; i < file->num_points; ++i) {
    const std::string& label = file->labels[i];
    if (auto it = by_label.find(label); it != by_label.end()) {
      file->kinds[i] = it->second;
      continue;
    }
    if (label.empty() || label[0] == '*') {
      file->kinds[i] = C3dPointKind::kUnlabeled;
      continue;
    }
    // Plug-in Gait's segment axes: XXXO, XXXA, XXXL, XXXP all present.
    if (label.size() == 4) {
      const std::string stem = label.substr(0, 3);
      if (std::string("OALP").find(label[3]) != std::string::npos && names.count(stem + "O") &&
          names.count(stem + "A") && names.count(stem + "L") && names.count(stem + "P")) {
        file->kinds[i] = C3dPointKind::kVirtual;
        continue;
      }
    }
    const std::string u = Upper(label);
    auto ends_with = [&](const std::string& s) {
      return u.size() >= s.size() && u.compare(u.size() - s.size(), s.size(), s) == 0;
    };
    if (u.find("CENTREOFMASS") != std::string::npos ||
        u.find("CENTEROFMASS") != std::string::npos || (ends_with("JC") && u.size() > 2)) {
      file->kinds[i] = C3dPointKind::kVirtual;
    } else if (ends_with("ANGLES") || ends_with("ANGLE")) {
      file->kinds[i] = C3dPointKind::kAngle;
    } else if (ends_with("FORCE")) {
      file->kinds[i] = C3dPointKind::kForce;
    } else if (ends_with("MOMENT")) {
      file->kinds[i] = C3dPointKind::kMoment;
    } else if (ends_with("POWER")) {
      file->kinds[i] = C3dPointKind::kPower;
    }
  }
}

// LABELS, LABELS2, LABELS3, ... concatenated.
std::vector<std::string> Continued(const C3dFile& file, const std::string& name) {
  std::vector<std::string> all;
  for (int k = 1;; ++k) {
    const C3dParameter* p = file.Find("POINT", k == 1 ? name : name + std::to_string(k));
    if (p == nullptr) break;
    if (p->type != -1) break;
    const std::vector<std::string> part = p->Strings();
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}

}  // namespace

const char* ToString(C3dPointKind kind) {
  switch (kind) {
    case C3dPointKind::kMarker:
      return "marker";
    case C3dPointKind::kUnlabeled:
      return "unlabeled";
    case C3dPointKind::kAngle:
      return "angle";
    case C3dPointKind::kForce:
      return "force";
    case C3dPointKind::kMoment:
      return "moment";
    case C3dPointKind::kPower:
      return "power";
    case C3dPointKind::kScalar:
      return "scalar";
    case C3dPointKind::kVirtual:
      return "virtual";
  }
  return "?";
}

int64_t C3dParameter::NumValues() const {
  int64_t n = 1;
  for (int d : dims) n *= d;
  return n;
}

std::vector<std::string> C3dParameter::Strings() const {
  std::vector<std::string> out;
  if (type != -1) return out;
  const std::string all(raw.begin(), raw.end());
  if (dims.size() <= 1) {
    out.push_back(Trim(all));
    return out;
  }
  const size_t width = static_cast<size_t>(dims[0]);
  if (width == 0) return out;
  for (size_t start = 0; start + width <= all.size(); start += width) {
    out.push_back(Trim(all.substr(start, width)));
  }
  return out;
}

std::vector<double> C3dParameter::Numbers(bool unsigned16) const {
  std::vector<double> out;
  if (type == 4) {
    for (float f : floats) out.push_back(f);
  } else if (type == 2) {
    for (int i : ints) out.push_back(unsigned16 ? static_cast<uint16_t>(i) : i);
  } else if (type == 1) {
    for (int i : ints) out.push_back(i);
  }
  return out;
}

const C3dParameter* C3dFile::Find(const std::string& group, const std::string& name) const {
  for (const C3dParameter& p : parameters) {
    if (p.group == group && p.name == name) return &p;
  }
  return nullptr;
}

C3dFile ParseC3d(const std::vector<uint8_t>& bytes, const std::string& source,
                 const C3dReadOptions& options) {
  Reader in(bytes, source);
  C3dFile file;
  if (in.size() < kBlock) {
    throw InputError(source, Byte(in.size()),
                     "too short for a C3D file (" + std::to_string(in.size()) +
                         " bytes; the header alone is 512)",
                     "give a complete C3D file");
  }
  if (bytes[1] != 0x50) {
    throw InputError(source, "byte 2",
                     "not a C3D file (byte 2 is " + std::to_string(bytes[1]) + ", not 80)",
                     "give a C3D file");
  }
  file.parameter_block = bytes[0];
  if (file.parameter_block < 1) {
    throw InputError(source, "byte 1", "the parameter section's block number is 0",
                     "the header is damaged; export the file again");
  }
  const int64_t section_begin = (file.parameter_block - 1) * kBlock;
  in.Need(section_begin, 4, "the parameter section's header");
  const int num_blocks = bytes[section_begin + 2];
  const int processor = bytes[section_begin + 3];
  if (processor < 84 || processor > 86) {
    throw InputError(
        source, Byte(section_begin + 3),
        "unknown processor type " + std::to_string(processor) + " (84 Intel, 85 DEC, 86 MIPS)",
        "the parameter section is damaged; export the file again");
  }
  file.processor = static_cast<C3dProcessor>(processor);
  in.set_processor(file.processor);

  file.header_num_points = in.U16(2, "the header");
  file.header_analog_per_frame = in.U16(4, "the header");
  file.first_frame = in.U16(6, "the header");
  file.last_frame = in.U16(8, "the header");
  file.header_scale = in.F32(12, "the header");
  file.header_data_start = in.U16(16, "the header");
  file.header_rate = in.F32(20, "the header");

  int64_t section_end = section_begin + std::max(num_blocks, 1) * kBlock;
  // Some writers (c3d.org sample13) put a wrong block count there while the
  // parameters run on up to the data: read up to the data's block then.
  const int64_t data_block_begin = (int64_t{file.header_data_start} - 1) * kBlock;
  const int64_t declared_end = section_end;
  if (file.header_data_start > file.parameter_block && data_block_begin > section_end) {
    section_end = std::min(data_block_begin, in.size());
  }
  if (section_end > in.size()) {
    file.warnings.push_back("the parameter section claims " + std::to_string(num_blocks) +
                            " blocks, more than the file holds; read to the end of the file");
    section_end = in.size();
  }
  if (ParseParameters(in, section_begin, section_end, &file) > declared_end) {
    file.warnings.push_back("the parameter section claims " + std::to_string(num_blocks) +
                            " blocks, but its parameters run on; they are read up to the data");
  }

  // Points.
  file.num_points = file.header_num_points;
  if (const int64_t used = ParamInt(file.Find("POINT", "USED"), -1);
      used >= 0 && used != file.num_points) {
    file.warnings.push_back("POINT:USED is " + std::to_string(used) + " but the header says " +
                            std::to_string(file.num_points) +
                            " points; the header's count is used");
  }

  // Storage and scale.
  file.scale = file.header_scale;
  if (const C3dParameter* p = file.Find("POINT", "SCALE"); p != nullptr && !p->Numbers().empty()) {
    file.scale = p->Numbers()[0];
  } else {
    file.warnings.push_back("POINT:SCALE is missing; the header's scale " +
                            std::to_string(file.header_scale) + " is used");
  }
  if (!std::isfinite(file.scale) || file.scale == 0) {
    if (file.header_scale != 0 && std::isfinite(file.header_scale)) {
      file.warnings.push_back("POINT:SCALE is 0 or not finite; the header's scale is used");
      file.scale = file.header_scale;
    } else {
      throw InputError(source, "parameter POINT:SCALE",
                       "the scale of the point data is 0 (and so is the header's)",
                       "the file cannot be decoded without a scale; export it again");
    }
  }
  file.float_storage = file.scale < 0;

  // Rate.
  file.frame_rate_hz = file.header_rate;
  if (const C3dParameter* p = file.Find("POINT", "RATE");
      p != nullptr && !p->Numbers().empty() && p->Numbers()[0] > 0) {
    const double rate = p->Numbers()[0];
    if (file.header_rate > 0 && std::abs(rate - file.header_rate) > 1e-3 * rate) {
      file.warnings.push_back("POINT:RATE is " + std::to_string(rate) + " Hz but the header says " +
                              std::to_string(file.header_rate) + " Hz; POINT:RATE is used");
    }
    file.frame_rate_hz = rate;
  } else {
    file.warnings.push_back("POINT:RATE is missing or not positive; the header's rate " +
                            std::to_string(file.header_rate) + " Hz is used");
  }
  if (!(file.frame_rate_hz > 0) || !std::isfinite(file.frame_rate_hz)) {
    throw InputError(source, "parameter POINT:RATE",
                     "no frame rate: POINT:RATE is missing and the header's rate is " +
                         std::to_string(file.header_rate),
                     "the file cannot be imported without a frame rate");
  }

  // Frames: the header's first and last frame (16-bit); longer trials use
  // TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (two 16-bit halves).
  int64_t first = file.first_frame;
  int64_t last = file.last_frame;
  const C3dParameter* start_field = file.Find("TRIAL", "ACTUAL_START_FIELD");
  const C3dParameter* end_field = file.Find("TRIAL", "ACTUAL_END_FIELD");
  if (start_field && end_field && start_field->type == 2 && end_field->type == 2 &&
      start_field->ints.size() == 2 && end_field->ints.size() == 2) {
    const int64_t s = static_cast<uint16_t>(start_field->ints[0]) +
                      65536 * static_cast<int64_t>(static_cast<uint16_t>(start_field->ints[1]));
    const int64_t e = static_cast<uint16_t>(end_field->ints[0]) +
                      65536 * static_cast<int64_t>(static_cast<uint16_t>(end_field->ints[1]));
    if (e > 65535 && e >= s && s >= 1) {
      first = s;
      last = e;
    }
  }
  int64_t num_frames = last - first + 1;
  if (num_frames < 0) num_frames = 0;
  if (num_frames > std::numeric_limits<int>::max()) {
    throw InputError(source, "parameter TRIAL:ACTUAL_END_FIELD",
                     "the trial claims " + std::to_string(num_frames) + " frames",
                     "the file is damaged; export it again");
  }
  file.first_frame = static_cast<int>(first);
  file.last_frame = static_cast<int>(last);

  // Data start.
  file.data_start = file.header_data_start;
  if (const int64_t ds = ParamInt(file.Find("POINT", "DATA_START"), 0); ds > 0) {
    if (ds != file.header_data_start) {
      file.warnings.push_back("POINT:DATA_START is " + std::to_string(ds) +
                              " but the header says " + std::to_string(file.header_data_start) +
                              "; POINT:DATA_START is used");
    }
    file.data_start = static_cast<int>(ds);
  } else {
    file.warnings.push_back("POINT:DATA_START is missing or 0; the header's block " +
                            std::to_string(file.header_data_start) + " is used");
  }
  if (file.data_start < 1) {
    throw InputError(source, "byte 17", "the data section's block number is 0",
                     "the header is damaged; export the file again");
  }
  if (num_frames > 0 && file.data_start <= file.parameter_block) {
    throw InputError(source, "parameter POINT:DATA_START",
                     "the data start at block " + std::to_string(file.data_start) +
                         ", inside the header or the parameter section (block " +
                         std::to_string(file.parameter_block) + ")",
                     "the file is damaged; export it again");
  }

  // Units.
  if (const C3dParameter* p = file.Find("POINT", "UNITS"); p != nullptr && p->type == -1) {
    const std::vector<std::string> s = p->Strings();
    file.units = s.empty() ? "" : s[0];
  } else {
    file.units = "";
  }
  if (!MetersPerUnit(file.units, &file.meters_per_unit)) {
    file.warnings.push_back("POINT:UNITS is '" + file.units + "'; millimetres are assumed");
    file.meters_per_unit = 1e-3;
    file.units = "mm";
  }

  // Labels and descriptions.
  file.labels = Continued(file, "LABELS");
  if (static_cast<int>(file.labels.size()) < file.num_points) {
    file.warnings.push_back("POINT:LABELS names " + std::to_string(file.labels.size()) + " of " +
                            std::to_string(file.num_points) +
                            " points; the rest are named POINT<n>");
  }
  file.labels.resize(std::max<size_t>(file.labels.size(), file.num_points));
  file.labels.resize(file.num_points);
  for (int i = 0; i < file.num_points; ++i) {
    std::string clean;
    for (char c : file.labels[i]) {
      if (static_cast<unsigned char>(c) >= 32 && static_cast<unsigned char>(c) < 127)
        clean.push_back(c);
    }
    if (clean != file.labels[i]) {
      file.warnings.push_back("point " + std::to_string(i + 1) +
                              "'s label has unprintable characters; they are dropped");
    }
    file.labels[i] = Trim(clean);
    if (file.labels[i].empty()) file.labels[i] = "POINT" + std::to_string(i + 1);
  }
  file.descriptions = Continued(file, "DESCRIPTIONS");
  file.descriptions.resize(file.num_points);
  ClassifyPoints(&file);

  // The data.
  const int64_t word = file.float_storage ? 4 : 2;
  const int64_t frame_bytes = (4 * int64_t{file.num_points} + file.header_analog_per_frame) * word;
  const int64_t data_begin = (int64_t{file.data_start} - 1) * kBlock;
  if (num_frames > 0 && frame_bytes > 0) {
    const int64_t available = in.size() > data_begin ? (in.size() - data_begin) / frame_bytes : 0;
    if (available < num_frames) {
      const std::string where = "the file ends inside frame " + std::to_string(first + available) +
                                " of frames " + std::to_string(first) + " to " +
                                std::to_string(last) + " (" + std::to_string(available) + " of " +
                                std::to_string(num_frames) + " frames are complete)";
      if (!options.allow_truncated || available == 0) {
        throw InputError(source, "frame " + std::to_string(first + available), where,
                         available == 0 ? "the file is truncated; export it again"
                                        : "the file is truncated; export it again, or read its "
                                          "complete frames (mc-import --allow-truncated)");
      }
      file.warnings.push_back(where + ": read the " + std::to_string(available) +
                              " complete frames, " + std::to_string(num_frames - available) +
                              " frames are missing");
      num_frames = available;
    }
  }
  file.num_frames = static_cast<int>(num_frames);
  const int64_t n = num_frames * file.num_points;
  file.position.assign(n * 3, kNaN);
  file.residual.assign(n, -1.0f);
  const double scale = std::abs(file.scale);
  for (int64_t t = 0; t < num_frames; ++t) {
    const int64_t frame_at = data_begin + t * frame_bytes;
    for (int i = 0; i < file.num_points; ++i) {
      const int64_t at = frame_at + int64_t{i} * 4 * word;
      double xyz[3];
      int residual_word;
      if (file.float_storage) {
        for (int a = 0; a < 3; ++a) xyz[a] = in.F32Unchecked(at + 4 * a);
        const float r = in.F32Unchecked(at + 12);
        residual_word = std::isfinite(r) && std::abs(r) < 1e9 ? static_cast<int>(r) : -1;
        if (r < 0) residual_word = -1;
      } else {
        for (int a = 0; a < 3; ++a) {
          xyz[a] = static_cast<int16_t>(in.U16Unchecked(at + 2 * a)) * scale;
        }
        residual_word = static_cast<int16_t>(in.U16Unchecked(at + 6));
      }
      bool missing = residual_word < 0 || !std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) ||
                     !std::isfinite(xyz[2]);
      if (options.zero_is_missing && xyz[0] == 0 && xyz[1] == 0 && xyz[2] == 0) missing = true;
      const int64_t slot = t * file.num_points + i;
      if (missing) continue;
      for (int a = 0; a < 3; ++a) file.position[slot * 3 + a] = xyz[a];
      file.residual[slot] = static_cast<float>((residual_word & 0xff) * scale);
    }
  }
  return file;
}

C3dFile ReadC3dFile(const std::string& path, const C3dReadOptions& options) {
  std::ifstream stream(path, std::ios::binary);
  if (!stream) {
    throw InputError(path, "", "cannot open the file", "check the path and its permissions");
  }
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(stream)),
                             std::istreambuf_iterator<char>());
  if (stream.bad()) throw InputError(path, "", "cannot read the file", "check the disk");
  return ParseC3d(bytes, path, options);
}

// ---------------------------------------------------------------------------
// Writing (Intel, float storage).

namespace {

class ParameterWriter {
 public:
  int Group(const std::string& name, const std::string& description) {
    const int id = ++num_groups_;
    Record(name, -id);
    Body({static_cast<uint8_t>(description.size())});
    Body(std::vector<uint8_t>(description.begin(), description.end()));
    End();
    return id;
  }
  void Int16(int group, const std::string& name, const std::vector<int>& values, bool scalar) {
    Record(name, group);
    std::vector<uint8_t> body = {2};
    if (scalar) {
      body.push_back(0);
    } else {
      body.push_back(1);
      body.push_back(static_cast<uint8_t>(values.size()));
    }
    for (int v : values) {
      const uint16_t u = static_cast<uint16_t>(v);
      body.push_back(static_cast<uint8_t>(u & 0xff));
      body.push_back(static_cast<uint8_t>(u >> 8));
    }
    body.push_back(0);
    Body(body);
    End();
  }
  void Float(int group, const std::string& name, float value) {
    Record(name, group);
    std::vector<uint8_t> body = {4, 0};
    const uint32_t bits = std::bit_cast<uint32_t>(value);
    for (int b = 0; b < 4; ++b) body.push_back(static_cast<uint8_t>(bits >> (8 * b)));
    body.push_back(0);
    Body(body);
    End();
  }
  // A 1-D char parameter (one string) or a 2-D one (strings of equal width).
  void Chars(int group, const std::string& name, const std::vector<std::string>& strings,
             bool one_string) {
    Record(name, group);
    std::vector<uint8_t> body = {static_cast<uint8_t>(-1 & 0xff)};
    if (one_string) {
      body.push_back(1);
      body.push_back(static_cast<uint8_t>(strings[0].size()));
      body.insert(body.end(), strings[0].begin(), strings[0].end());
    } else {
      size_t width = 4;
      for (const std::string& s : strings) width = std::max(width, s.size());
      MC_CHECK(width <= 255) << "C3D " << name << ": a label longer than 255 characters";
      body.push_back(2);
      body.push_back(static_cast<uint8_t>(width));
      body.push_back(static_cast<uint8_t>(strings.size()));
      for (const std::string& s : strings) {
        std::string padded = s;
        padded.resize(width, ' ');
        body.insert(body.end(), padded.begin(), padded.end());
      }
    }
    body.push_back(0);
    Body(body);
    End();
  }
  // The parameter section (header bytes and records), padded to blocks; the
  // last record's offset is 0.
  std::vector<uint8_t> Finish(int* num_blocks) {
    if (last_offset_at_ >= 0) {
      bytes_[last_offset_at_] = 0;
      bytes_[last_offset_at_ + 1] = 0;
    }
    std::vector<uint8_t> section = {1, 0x50, 0, static_cast<uint8_t>(C3dProcessor::kIntel)};
    section.insert(section.end(), bytes_.begin(), bytes_.end());
    const int64_t blocks = (static_cast<int64_t>(section.size()) + kBlock - 1) / kBlock;
    MC_CHECK(blocks <= 255) << "C3D parameter section too large";
    section.resize(blocks * kBlock, 0);
    section[2] = static_cast<uint8_t>(blocks);
    *num_blocks = static_cast<int>(blocks);
    return section;
  }

 private:
  void Record(const std::string& name, int id) {
    MC_CHECK(!name.empty() && name.size() <= 127) << name;
    record_start_ = bytes_.size();
    bytes_.push_back(static_cast<uint8_t>(name.size()));
    bytes_.push_back(static_cast<uint8_t>(static_cast<int8_t>(id)));
    bytes_.insert(bytes_.end(), name.begin(), name.end());
    offset_at_ = static_cast<int64_t>(bytes_.size());
    bytes_.push_back(0);
    bytes_.push_back(0);
  }
  void Body(const std::vector<uint8_t>& body) {
    bytes_.insert(bytes_.end(), body.begin(), body.end());
  }
  void End() {
    const int64_t offset = static_cast<int64_t>(bytes_.size()) - offset_at_;
    MC_CHECK(offset < 32768) << "C3D parameter record too large";
    bytes_[offset_at_] = static_cast<uint8_t>(offset & 0xff);
    bytes_[offset_at_ + 1] = static_cast<uint8_t>(offset >> 8);
    last_offset_at_ = offset_at_;
  }

  std::vector<uint8_t> bytes_;
  size_t record_start_ = 0;
  int64_t offset_at_ = -1;
  int64_t last_offset_at_ = -1;
  int num_groups_ = 0;
};

void PutU16(std::vector<uint8_t>& b, int64_t at, int v) {
  const uint16_t u = static_cast<uint16_t>(v);
  b[at] = static_cast<uint8_t>(u & 0xff);
  b[at + 1] = static_cast<uint8_t>(u >> 8);
}
void PutF32(std::vector<uint8_t>& b, int64_t at, float v) {
  const uint32_t bits = std::bit_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(bits >> (8 * i));
}

std::vector<uint8_t> BuildParameters(const C3dWriteData& data, int data_start, int* num_blocks) {
  const int m = static_cast<int>(data.labels.size());
  const int64_t last = int64_t{data.first_frame} + data.num_frames - 1;
  ParameterWriter w;
  const int point = w.Group("POINT", "3-D point parameters");
  w.Int16(point, "USED", {m}, true);
  w.Int16(point, "FRAMES", {std::min(data.num_frames, 65535)}, true);
  w.Int16(point, "DATA_START", {data_start}, true);
  w.Float(point, "SCALE", -1.0f);
  w.Float(point, "RATE", static_cast<float>(data.frame_rate_hz));
  w.Chars(point, "UNITS", {"mm"}, true);
  for (int k = 0; k * 255 < std::max(m, 1); ++k) {
    const auto begin = data.labels.begin() + std::min(m, k * 255);
    const auto end = data.labels.begin() + std::min(m, (k + 1) * 255);
    std::vector<std::string> part(begin, end);
    if (part.empty()) part.push_back("");
    w.Chars(point, k == 0 ? "LABELS" : "LABELS" + std::to_string(k + 1), part, false);
  }
  const int analog = w.Group("ANALOG", "analog data parameters");
  w.Int16(analog, "USED", {0}, true);
  w.Float(analog, "RATE", static_cast<float>(data.frame_rate_hz));
  const int trial = w.Group("TRIAL", "trial parameters");
  w.Int16(trial, "ACTUAL_START_FIELD",
          {static_cast<int>(data.first_frame & 0xffff), static_cast<int>(data.first_frame >> 16)},
          false);
  w.Int16(trial, "ACTUAL_END_FIELD",
          {static_cast<int>(last & 0xffff), static_cast<int>(last >> 16)}, false);
  return w.Finish(num_blocks);
}

}  // namespace

std::vector<uint8_t> C3dBytes(const C3dWriteData& data) {
  const int m = static_cast<int>(data.labels.size());
  MC_CHECK(data.position_m.size() == static_cast<size_t>(data.num_frames) * m * 3)
      << "C3dWriteData: position_m has " << data.position_m.size() << " values";
  MC_CHECK(data.frame_rate_hz > 0 && data.first_frame >= 1 && m <= 65535);
  // Two passes: the parameter section's size does not depend on DATA_START's value.
  int num_blocks = 0;
  BuildParameters(data, 0, &num_blocks);
  const int data_start = kC3dParameterBlock + num_blocks;
  std::vector<uint8_t> parameters = BuildParameters(data, data_start, &num_blocks);
  MC_CHECK(kC3dParameterBlock + num_blocks == data_start);

  std::vector<uint8_t> out(kBlock, 0);
  out[0] = kC3dParameterBlock;
  out[1] = 0x50;
  const int64_t last = int64_t{data.first_frame} + data.num_frames - 1;
  PutU16(out, 2, m);
  PutU16(out, 4, 0);
  PutU16(out, 6, static_cast<int>(std::min<int64_t>(data.first_frame, 65535)));
  PutU16(out, 8, static_cast<int>(std::min<int64_t>(last, 65535)));
  PutU16(out, 10, 0);
  PutF32(out, 12, -1.0f);
  PutU16(out, 16, data_start);
  PutU16(out, 18, 0);
  PutF32(out, 20, static_cast<float>(data.frame_rate_hz));
  out.insert(out.end(), parameters.begin(), parameters.end());

  const size_t data_begin = out.size();
  out.resize(data_begin + static_cast<size_t>(data.num_frames) * m * 16, 0);
  for (int64_t t = 0; t < data.num_frames; ++t) {
    for (int i = 0; i < m; ++i) {
      const int64_t slot = t * m + i;
      const double* p = &data.position_m[slot * 3];
      const int64_t at = static_cast<int64_t>(data_begin) + slot * 16;
      const bool missing = !std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]);
      for (int a = 0; a < 3; ++a)
        PutF32(out, at + 4 * a, missing ? 0.0f : static_cast<float>(p[a] * 1000.0));
      PutF32(out, at + 12, missing ? -1.0f : 0.0f);
    }
  }
  out.resize((out.size() + kBlock - 1) / kBlock * kBlock, 0);
  return out;
}

void WriteC3dFile(const std::string& path, const C3dWriteData& data) {
  const std::vector<uint8_t> bytes = C3dBytes(data);
  AtomicOutputFile output(path);
  {
    std::ofstream stream(output.temp_path(), std::ios::binary);
    stream.write(reinterpret_cast<const char*>(bytes.data()),
                 static_cast<std::streamsize>(bytes.size()));
    stream.flush();
    if (!stream)
      throw InputError(path, "", "cannot write the file", "check the disk and permissions");
  }
  output.Commit();
}

}  // namespace mc
