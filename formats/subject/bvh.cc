#include "formats/subject/bvh.h"
#include "core/util/options_check.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string_view>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadPerDeg = kPi / 180.0;

struct Token {
  std::string_view text;
  int line = 0;    // 1-based
  int column = 0;  // 1-based
};

// The text split into lines (LF, CRLF or CR) and whitespace-separated tokens.
struct Lexed {
  std::vector<Token> tokens;
  std::vector<int> first_token_of_line;  // per line (1-based index - 1)
  int num_lines = 0;
};

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f'; }

Lexed Lex(std::string_view text) {
  Lexed lexed;
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // BOM
  size_t pos = 0;
  int line = 0;
  while (pos <= text.size()) {
    // One line: [pos, end).
    size_t end = pos;
    while (end < text.size() && text[end] != '\n' && text[end] != '\r') ++end;
    ++line;
    lexed.first_token_of_line.push_back(static_cast<int>(lexed.tokens.size()));
    size_t i = pos;
    while (i < end) {
      while (i < end && IsSpace(text[i])) ++i;
      if (i >= end) break;
      size_t j = i;
      while (j < end && !IsSpace(text[j])) ++j;
      lexed.tokens.push_back(Token{text.substr(i, j - i), line, static_cast<int>(i - pos) + 1});
      i = j;
    }
    if (end >= text.size()) break;
    pos = end + ((text[end] == '\r' && end + 1 < text.size() && text[end + 1] == '\n') ? 2 : 1);
  }
  lexed.num_lines = line;
  return lexed;
}

bool ParseNumber(std::string_view text, double* value) {
  if (!text.empty() && text[0] == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), *value);
  return result.ec == std::errc() && result.ptr == text.data() + text.size() &&
         std::isfinite(*value);
}

bool ParseCount(std::string_view text, long* value) {
  if (text.empty()) return false;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), *value);
  return result.ec == std::errc() && result.ptr == text.data() + text.size();
}

bool EqualsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

bool ParseChannel(std::string_view text, BvhChannel* channel) {
  for (BvhChannel c : {BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition,
                       BvhChannel::kXrotation, BvhChannel::kYrotation, BvhChannel::kZrotation}) {
    if (EqualsNoCase(text, ToString(c))) {
      *channel = c;
      return true;
    }
  }
  return false;
}

std::string Quoted(std::string_view text) {
  std::string s(text.substr(0, 40));
  if (text.size() > 40) s += "...";
  return "'" + s + "'";
}

std::string LinePlace(int line) { return "line " + std::to_string(line); }
std::string TokenPlace(const Token& t) {
  return "line " + std::to_string(t.line) + ", column " + std::to_string(t.column);
}

class BvhParser {
 public:
  BvhParser(const std::string& text, const std::string& source)
      : source_(source), lexed_(Lex(text)) {}

  BvhFile Parse() {
    ParseHierarchy();
    ParseMotion();
    return std::move(file_);
  }

 private:
  // An element being read: a joint, or the End Site of a joint.
  struct Open {
    int joint = -1;
    bool end_site = false;
    int line = 0;  // where it was opened
    bool has_offset = false;
    bool has_channels = false;
  };

  [[noreturn]] void Fail(const std::string& place, const std::string& problem,
                         const std::string& remedy) const {
    throw InputError(source_, place, problem, remedy);
  }

  bool AtEnd() const { return next_ >= lexed_.tokens.size(); }
  const Token& Peek() const { return lexed_.tokens[next_]; }
  // Where the file ends: the line of its last token.
  std::string EndPlace() const {
    return LinePlace(lexed_.tokens.empty() ? 1 : lexed_.tokens.back().line);
  }

  const Token& Next(const std::string& expected) {
    if (AtEnd()) {
      Fail(EndPlace(), "the file ends where " + expected + " was expected",
           "complete the file (is it truncated?)");
    }
    return lexed_.tokens[next_++];
  }

  // The rest of a line as a name (names may contain spaces); a trailing "{"
  // on the same line is left for the caller.
  std::string NameAfter(const Token& keyword) {
    std::string name;
    while (!AtEnd() && Peek().line == keyword.line && Peek().text != "{") {
      if (!name.empty()) name += ' ';
      name += std::string(Next("a name").text);
    }
    if (name.empty()) {
      Fail(TokenPlace(keyword), std::string(keyword.text) + " without a name",
           "write '" + std::string(keyword.text) + " <name>' on one line");
    }
    return name;
  }

  void ExpectOpenBrace(const std::string& after, int line) {
    const Token& t = Next("'{' after " + after);
    if (t.text != "{") {
      Fail(TokenPlace(t),
           "expected '{' after " + after + " (line " + std::to_string(line) + "), found " +
               Quoted(t.text),
           "open the block with '{'");
    }
  }

  double NumberToken(const std::string& what) {
    const Token& t = Next(what);
    double value = 0;
    if (!ParseNumber(t.text, &value)) {
      Fail(TokenPlace(t), what + " is not a finite number: " + Quoted(t.text),
           "write a decimal number such as -1.25");
    }
    return value;
  }

  std::string OpenName(const Open& open) const {
    const std::string& name = file_.joints[open.joint].name;
    return open.end_site ? "the End Site of joint '" + name + "'" : "joint '" + name + "'";
  }

  void ParseHierarchy() {
    if (AtEnd()) Fail("line 1", "the file is empty", "a BVH file starts with HIERARCHY");
    const Token& first = Next("HIERARCHY");
    if (first.text != "HIERARCHY") {
      Fail(TokenPlace(first), "expected HIERARCHY, found " + Quoted(first.text),
           "a BVH file starts with the word HIERARCHY");
    }
    const Token& root = Next("ROOT");
    if (root.text != "ROOT") {
      Fail(TokenPlace(root), "expected ROOT, found " + Quoted(root.text),
           "the hierarchy starts with 'ROOT <name>'");
    }
    AddJoint(NameAfter(root), -1);
    ExpectOpenBrace("ROOT " + file_.joints[0].name, root.line);

    std::vector<Open> stack;
    stack.push_back(Open{0, false, root.line});
    while (!stack.empty()) {
      if (AtEnd()) {
        Fail(EndPlace(),
             "the file ends inside " + OpenName(stack.back()) + " (opened at line " +
                 std::to_string(stack.back().line) + "): unbalanced braces",
             "close every '{' with a '}' and add the MOTION section");
      }
      const Token& t = Next("a hierarchy keyword");
      Open& open = stack.back();
      BvhJoint& joint = file_.joints[open.joint];
      BvhChannel channel;
      if (t.text == "OFFSET") {
        if (open.has_offset) {
          Fail(TokenPlace(t), "a second OFFSET in " + OpenName(open), "keep one OFFSET line");
        }
        Eigen::Vector3d offset;
        for (int k = 0; k < 3; ++k)
          offset[k] = NumberToken("OFFSET value " + std::to_string(k + 1));
        (open.end_site ? joint.end_site_offset : joint.offset) = offset;
        open.has_offset = true;
      } else if (t.text == "CHANNELS") {
        if (open.end_site) {
          Fail(TokenPlace(t), "CHANNELS in " + OpenName(open), "an End Site has only an OFFSET");
        }
        if (open.has_channels) {
          Fail(TokenPlace(t), "a second CHANNELS line in " + OpenName(open),
               "keep one CHANNELS line");
        }
        ParseChannels(t, &joint);
        open.has_channels = true;
      } else if (t.text == "JOINT") {
        if (open.end_site) {
          Fail(TokenPlace(t), "JOINT inside " + OpenName(open), "an End Site has no children");
        }
        if (!open.has_offset) {
          Fail(TokenPlace(t), OpenName(open) + " has no OFFSET before its first child",
               "write 'OFFSET x y z' right after the '{'");
        }
        const int parent = open.joint;
        const int index = AddJoint(NameAfter(t), parent);
        ExpectOpenBrace("JOINT " + file_.joints[index].name, t.line);
        stack.push_back(Open{index, false, t.line});
      } else if (t.text == "End") {
        if (open.end_site) Fail(TokenPlace(t), "End Site inside an End Site", "close it first");
        if (!open.has_offset) {
          Fail(TokenPlace(t), OpenName(open) + " has no OFFSET before its End Site",
               "write 'OFFSET x y z' right after the '{'");
        }
        if (!AtEnd() && Peek().line == t.line && EqualsNoCase(Peek().text, "Site")) Next("Site");
        if (joint.end_site) {
          Fail(TokenPlace(t), "a second End Site in joint '" + joint.name + "'",
               "a joint has at most one End Site");
        }
        ExpectOpenBrace("End Site", t.line);
        joint.end_site = true;
        stack.push_back(Open{open.joint, true, t.line});
      } else if (t.text == "}") {
        if (!open.has_offset) {
          Fail(TokenPlace(t),
               OpenName(open) + " (line " + std::to_string(open.line) + ") has no OFFSET",
               "write 'OFFSET x y z' in it");
        }
        stack.pop_back();
      } else if (ParseChannel(t.text, &channel)) {
        Fail(TokenPlace(t),
             "channel name " + Quoted(t.text) + " after the end of the CHANNELS list of joint '" +
                 joint.name + "': its count is smaller than the number of channels listed",
             "make the CHANNELS count equal the number of channel names");
      } else if (t.text == "MOTION" || t.text == "ROOT") {
        Fail(TokenPlace(t),
             std::string(t.text) + " inside " + OpenName(open) + " (opened at line " +
                 std::to_string(open.line) + "): unbalanced braces",
             "close every '{' with a '}'");
      } else {
        Fail(TokenPlace(t), "unexpected " + Quoted(t.text) + " in " + OpenName(open),
             "expected OFFSET, CHANNELS, JOINT, End Site or '}'");
      }
    }
  }

  int AddJoint(const std::string& name, int parent) {
    BvhJoint joint;
    joint.name = name;
    joint.parent = parent;
    file_.joints.push_back(joint);
    return static_cast<int>(file_.joints.size()) - 1;
  }

  void ParseChannels(const Token& keyword, BvhJoint* joint) {
    const Token& count_token = Next("the channel count");
    long count = 0;
    if (!ParseCount(count_token.text, &count) || count < 0) {
      Fail(TokenPlace(count_token),
           "the CHANNELS count of joint '" + joint->name +
               "' is not a whole number: " + Quoted(count_token.text),
           "write 'CHANNELS <n> <names>', e.g. 'CHANNELS 3 Zrotation Xrotation Yrotation'");
    }
    joint->first_channel = file_.num_channels;
    for (long k = 0; k < count; ++k) {
      if (AtEnd()) Next("channel names");
      const Token& t = Peek();
      BvhChannel channel;
      if (!ParseChannel(t.text, &channel)) {
        Fail(TokenPlace(keyword),
             "CHANNELS of joint '" + joint->name + "' (line " + std::to_string(keyword.line) +
                 ") declares " + std::to_string(count) + " channels but lists " +
                 std::to_string(k) + " (then " + Quoted(t.text) + ")",
             "make the count equal the number of channel names (Xposition ... Zrotation)");
      }
      if (std::find(joint->channels.begin(), joint->channels.end(), channel) !=
          joint->channels.end()) {
        Fail(TokenPlace(t),
             "channel " + Quoted(t.text) + " is listed twice for joint '" + joint->name + "'",
             "list each channel once");
      }
      Next("a channel name");
      joint->channels.push_back(channel);
    }
    file_.num_channels += static_cast<int>(count);
  }

  void ParseMotion() {
    if (AtEnd()) {
      Fail(EndPlace(), "no MOTION section after the hierarchy",
           "add 'MOTION', 'Frames: N', 'Frame Time: t' and the frame rows");
    }
    const Token& motion = Next("MOTION");
    if (motion.text == "ROOT") {
      Fail(TokenPlace(motion), "a second ROOT: this reader reads one skeleton per file",
           "split the file into one BVH per skeleton");
    }
    if (motion.text != "MOTION") {
      Fail(TokenPlace(motion),
           "expected MOTION after the hierarchy, found " + Quoted(motion.text) +
               (motion.text == "}" ? " (unbalanced braces: one '}' too many)" : ""),
           "the hierarchy ends with the root's '}', then comes MOTION");
    }
    // Frames: N
    const Token& frames = Next("'Frames:'");
    std::string_view frames_value;
    int frames_line = frames.line;
    if (frames.text.substr(0, 7) == "Frames:" && frames.text.size() > 7) {
      frames_value = frames.text.substr(7);
    } else if (frames.text == "Frames:") {
      frames_value = Next("the frame count").text;
    } else {
      Fail(TokenPlace(frames), "expected 'Frames:' after MOTION, found " + Quoted(frames.text),
           "write 'Frames: <count>'");
    }
    long num_frames = 0;
    if (!ParseCount(frames_value, &num_frames) || num_frames < 0 || num_frames > 100000000) {
      Fail(LinePlace(frames_line),
           "the frame count " + Quoted(frames_value) + " is not a whole number from 0 to 100000000",
           "write 'Frames: <count>'");
    }
    // Frame Time: t
    const Token& frame = Next("'Frame Time:'");
    std::string_view time_value;
    bool ok = frame.text == "Frame" && !AtEnd() && Peek().line == frame.line;
    if (ok) {
      const Token& time = Next("'Time:'");
      if (time.text == "Time:") {
        time_value = Next("the frame time").text;
      } else if (time.text.substr(0, 5) == "Time:" && time.text.size() > 5) {
        time_value = time.text.substr(5);
      } else {
        ok = false;
      }
    }
    if (!ok) {
      Fail(TokenPlace(frame), "expected 'Frame Time: <seconds>' after the Frames line",
           "write 'Frame Time: 0.0083333' (seconds per frame)");
    }
    const int time_line = lexed_.tokens[next_ - 1].line;
    double frame_time = 0;
    if (!ParseNumber(time_value, &frame_time) || frame_time <= 0) {
      Fail(LinePlace(time_line),
           "the frame time " + Quoted(time_value) + " is not a positive number of seconds",
           "write 'Frame Time: <seconds per frame>', e.g. 0.0083333 for 120 Hz");
    }
    if (!AtEnd() && Peek().line == time_line) {
      Fail(TokenPlace(Peek()), "unexpected " + Quoted(Peek().text) + " after the frame time",
           "start the frame rows on the next line");
    }

    // Frame rows: one per non-blank line.
    const int n = file_.num_channels;
    std::vector<double> values;
    int rows = 0;
    for (int line = time_line + 1; line <= lexed_.num_lines; ++line) {
      const int begin = lexed_.first_token_of_line[line - 1];
      const int end = line < lexed_.num_lines ? lexed_.first_token_of_line[line]
                                              : static_cast<int>(lexed_.tokens.size());
      if (begin == end) continue;  // blank
      ++rows;
      if (rows > num_frames) {
        Fail(LinePlace(line),
             "more frame rows than 'Frames: " + std::to_string(num_frames) + "' (line " +
                 std::to_string(frames_line) + ") says",
             "correct the Frames count or remove the extra rows");
      }
      if (end - begin != n) {
        Fail(LinePlace(line),
             "frame row " + std::to_string(rows) + " has " + std::to_string(end - begin) +
                 " values; the hierarchy has " + std::to_string(n) + " channels",
             "each frame row needs one value per channel, in hierarchy order");
      }
      for (int k = begin; k < end; ++k) {
        double value = 0;
        if (!ParseNumber(lexed_.tokens[k].text, &value)) {
          Fail(TokenPlace(lexed_.tokens[k]),
               "value " + std::to_string(k - begin + 1) + " of frame row " + std::to_string(rows) +
                   " is not a finite number: " + Quoted(lexed_.tokens[k].text),
               "write decimal numbers separated by spaces");
        }
        values.push_back(value);
      }
    }
    if (n > 0 && rows != num_frames) {
      Fail(LinePlace(frames_line),
           "'Frames: " + std::to_string(num_frames) + "' but the file has " + std::to_string(rows) +
               " frame rows",
           "correct the Frames count (or the file is truncated)");
    }
    file_.num_frames = static_cast<int>(num_frames);
    file_.frame_time_s = frame_time;
    file_.motion.resize(num_frames, n);
    if (n > 0) {
      for (int f = 0; f < num_frames; ++f) {
        for (int c = 0; c < n; ++c) file_.motion(f, c) = values[static_cast<size_t>(f) * n + c];
      }
    }
  }

  const std::string& source_;
  Lexed lexed_;
  size_t next_ = 0;
  BvhFile file_;
};

// Of the rotation vectors of the same rotation as r (u (theta + 2 pi k)), the
// one nearest `reference`.
Eigen::Vector3d NearestEquivalent(const Eigen::Vector3d& r, const Eigen::Vector3d& reference) {
  const double theta = r.norm();
  if (theta < 1e-12) {
    const double reference_norm = reference.norm();
    if (reference_norm < kPi) return r;
    const double k = std::round(reference_norm / (2 * kPi));
    return reference / reference_norm * (2 * kPi * k) + r;
  }
  const Eigen::Vector3d axis = r / theta;
  const double k0 = std::round((axis.dot(reference) - theta) / (2 * kPi));
  Eigen::Vector3d best = r;
  double best_distance = (r - reference).squaredNorm();
  for (double k = k0 - 1; k <= k0 + 1; k += 1) {
    const Eigen::Vector3d candidate = axis * (theta + 2 * kPi * k);
    const double distance = (candidate - reference).squaredNorm();
    if (distance < best_distance) {
      best_distance = distance;
      best = candidate;
    }
  }
  return best;
}

bool HasPositionChannels(const BvhJoint& joint) {
  return std::any_of(joint.channels.begin(), joint.channels.end(),
                     [](BvhChannel c) { return !IsRotation(c); });
}

Eigen::Matrix3d UpRotation(const BvhImportOptions& options) {
  if (options.world_up == "z") {
    return Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  }
  return Eigen::Matrix3d::Identity();
}

// The model's joint type of BVH joint i (ModelFromBvh's rule).
JointType ExpectedJointType(const std::vector<BvhTranslationKind>& kinds, int i) {
  return i == 0 || kinds[i] == BvhTranslationKind::kAnimated ? JointType::kFree : JointType::kBall;
}

void CheckStructure(const BvhFile& bvh, const Model& model) {
  const int n = static_cast<int>(bvh.joints.size());
  if (model.num_links() != n) {
    throw std::invalid_argument("the model has " + std::to_string(model.num_links()) +
                                " links but the BVH skeleton " + std::to_string(n) + " joints");
  }
  if (bvh.motion.rows() != bvh.num_frames || bvh.motion.cols() != bvh.num_channels) {
    throw std::invalid_argument("the BVH motion matrix is not num_frames x num_channels");
  }
  const std::vector<BvhTranslationKind> kinds = BvhTranslationKinds(bvh);
  for (int i = 0; i < n; ++i) {
    const Link& link = model.link(i);
    if (link.parent != bvh.joints[i].parent || link.joint.type != ExpectedJointType(kinds, i)) {
      throw std::invalid_argument("link " + std::to_string(i) + " ('" + link.name +
                                  "') does not match BVH joint '" + bvh.joints[i].name +
                                  "' (parent or joint type): use the model ModelFromBvh made");
    }
  }
}

// BvhRestTranslation of every joint, given BvhTranslationKinds(bvh).
std::vector<Eigen::Vector3d> RestTranslations(const BvhFile& bvh,
                                              const std::vector<BvhTranslationKind>& kinds) {
  std::vector<Eigen::Vector3d> rest;
  for (size_t i = 0; i < bvh.joints.size(); ++i) {
    const bool folded = kinds[i] == BvhTranslationKind::kConstant && bvh.motion.rows() > 0;
    rest.push_back(folded ? BvhJointTranslation(bvh, static_cast<int>(i), 0)
                          : bvh.joints[i].offset);
  }
  return rest;
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string text;
  for (size_t i = 0; i < names.size() && i < 6; ++i) text += (i > 0 ? ", " : "") + names[i];
  if (names.size() > 6) text += ", ... (" + std::to_string(names.size()) + " in all)";
  return text;
}

}  // namespace

const char* ToString(BvhChannel channel) {
  switch (channel) {
    case BvhChannel::kXposition:
      return "Xposition";
    case BvhChannel::kYposition:
      return "Yposition";
    case BvhChannel::kZposition:
      return "Zposition";
    case BvhChannel::kXrotation:
      return "Xrotation";
    case BvhChannel::kYrotation:
      return "Yrotation";
    case BvhChannel::kZrotation:
      return "Zrotation";
  }
  return "?";
}

BvhFile ParseBvh(const std::string& text, const std::string& source_name) {
  return BvhParser(text, source_name).Parse();
}

BvhFile ReadBvhFile(const std::string& path) { return ParseBvh(yaml::ReadTextFile(path), path); }

std::vector<BvhTranslationKind> BvhTranslationKinds(const BvhFile& bvh) {
  std::vector<BvhTranslationKind> kinds;
  for (const BvhJoint& joint : bvh.joints) {
    BvhTranslationKind kind = BvhTranslationKind::kNone;
    for (size_t c = 0; c < joint.channels.size(); ++c) {
      if (IsRotation(joint.channels[c])) continue;
      if (kind == BvhTranslationKind::kNone) kind = BvhTranslationKind::kConstant;
      const int column = joint.first_channel + static_cast<int>(c);
      if (column >= bvh.motion.cols()) continue;
      for (int f = 1; f < bvh.motion.rows(); ++f) {
        // Exporters print a constant with the same digits: any change is motion.
        if (bvh.motion(f, column) != bvh.motion(0, column)) kind = BvhTranslationKind::kAnimated;
      }
    }
    kinds.push_back(kind);
  }
  return kinds;
}

Eigen::Vector3d BvhRestTranslation(const BvhFile& bvh, int joint) {
  return RestTranslations(bvh, BvhTranslationKinds(bvh))[joint];
}

std::vector<std::string> BvhTranslationNotes(const BvhFile& bvh) {
  const std::vector<BvhTranslationKind> kinds = BvhTranslationKinds(bvh);
  const std::vector<Eigen::Vector3d> rest = RestTranslations(bvh, kinds);
  std::vector<std::string> folded, differing, animated;
  for (size_t i = 1; i < kinds.size(); ++i) {
    const std::string& name = bvh.joints[i].name;
    if (kinds[i] == BvhTranslationKind::kAnimated) animated.push_back(name);
    if (kinds[i] != BvhTranslationKind::kConstant) continue;
    folded.push_back(name);
    if ((rest[i] - bvh.joints[i].offset).norm() > 0) {
      differing.push_back(name);
    }
  }
  std::vector<std::string> notes;
  if (!folded.empty()) {
    std::string note = std::to_string(folded.size()) +
                       " joints have position channels that are constant over the clip, folded "
                       "into their offsets (" +
                       JoinNames(folded) + ")";
    if (!differing.empty()) {
      note += "; for " + std::to_string(differing.size()) +
              " of them the value differs from the OFFSET and is used (" + JoinNames(differing) +
              ")";
    }
    notes.push_back(note);
  }
  if (!animated.empty()) {
    notes.push_back(std::to_string(animated.size()) +
                    " joints below the root have animated position channels and get translation "
                    "coordinates (free joints): " +
                    JoinNames(animated));
  }
  return notes;
}

void BvhImportOptions::Validate() const {
  constexpr const char* kName = "BvhImportOptions";
  if (!(meters_per_unit > 0) || !std::isfinite(meters_per_unit)) {
    ThrowOptionsError(
        kName, "meters_per_unit",
        "must be a positive finite number (got " + yaml::FormatDouble(meters_per_unit) + ")");
  }
  if (world_up != "y" && world_up != "z") {
    ThrowOptionsError(kName, "world_up", "must be \"y\" or \"z\" (got \"" + world_up + "\")");
  }
  if (!(capsule_radius_fraction >= 0) || !std::isfinite(capsule_radius_fraction)) {
    ThrowOptionsError(kName, "capsule_radius_fraction",
                      "must be >= 0 (got " + yaml::FormatDouble(capsule_radius_fraction) + ")");
  }
}

std::string BvhImportOptions::Check() const {
  try {
    Validate();
  } catch (const OptionsError& error) {
    return error.what();
  }
  return "";
}

Eigen::Matrix3d BvhJointRotation(const BvhFile& bvh, int joint, int frame) {
  const BvhJoint& j = bvh.joints[joint];
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  for (size_t c = 0; c < j.channels.size(); ++c) {
    if (!IsRotation(j.channels[c])) continue;
    const double angle = bvh.motion(frame, j.first_channel + static_cast<int>(c)) * kRadPerDeg;
    rotation =
        rotation * Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(ChannelAxis(j.channels[c])))
                       .toRotationMatrix();
  }
  return rotation;
}

Eigen::Vector3d BvhJointTranslation(const BvhFile& bvh, int joint, int frame) {
  const BvhJoint& j = bvh.joints[joint];
  Eigen::Vector3d translation = j.offset;
  for (size_t c = 0; c < j.channels.size(); ++c) {
    if (IsRotation(j.channels[c])) continue;
    translation[ChannelAxis(j.channels[c])] =
        bvh.motion(frame, j.first_channel + static_cast<int>(c));
  }
  return translation;
}

Model ModelFromBvh(const BvhFile& bvh, const BvhImportOptions& options) {
  options.Validate();
  if (bvh.joints.empty()) throw std::invalid_argument("the BVH file has no joints");
  const double scale = options.meters_per_unit;
  const Eigen::Matrix3d up = UpRotation(options);

  Model model;
  std::set<std::string> used;
  const int n = static_cast<int>(bvh.joints.size());
  const std::vector<BvhTranslationKind> kinds = BvhTranslationKinds(bvh);
  const std::vector<Eigen::Vector3d> rest = RestTranslations(bvh, kinds);
  for (int i = 0; i < n; ++i) {
    const BvhJoint& joint = bvh.joints[i];
    Link link;
    link.name = joint.name;
    for (int suffix = 2; used.count(link.name) > 0; ++suffix) {
      link.name = joint.name + "_" + std::to_string(suffix);
    }
    used.insert(link.name);
    link.parent = joint.parent;
    if (i == 0) {
      link.joint.type = JointType::kFree;
      // With position channels the root's translation is all in q (the BVH
      // OFFSET is only the rest pose); without them it is the OFFSET.
      const Eigen::Vector3d offset = HasPositionChannels(joint)
                                         ? Eigen::Vector3d::Zero()
                                         : Eigen::Vector3d(joint.offset * scale);
      link.parent_from_joint = Rigid3d(up, up * offset);
    } else {
      // Constant position channels are folded into the fixed translation;
      // animated ones make the joint free (its q translation moves it).
      link.joint.type = ExpectedJointType(kinds, i);
      link.parent_from_joint = Rigid3d(Eigen::Matrix3d::Identity(), rest[i] * scale);
    }
    // Capsule: from the origin to the farthest child (or End Site).
    Eigen::Vector3d end = joint.end_site ? joint.end_site_offset : Eigen::Vector3d::Zero();
    for (int c = i + 1; c < n; ++c) {
      if (bvh.joints[c].parent == i && rest[c].norm() > end.norm()) end = rest[c];
    }
    const double length = end.norm() * scale;
    if (length > 1e-12) {
      link.capsule.start = Eigen::Vector3d::Zero();
      link.capsule.end = end * scale;
      link.capsule.radius = options.capsule_radius_fraction * length;
    }
    model.AddLink(link);
  }
  return model;
}

Eigen::MatrixXd PoseFromBvhMotion(const BvhFile& bvh, const Model& model, double meters_per_unit) {
  CheckStructure(bvh, model);
  if (!(meters_per_unit > 0) || !std::isfinite(meters_per_unit)) {
    throw std::invalid_argument("meters_per_unit must be a positive finite number");
  }
  const int n = static_cast<int>(bvh.joints.size());
  Eigen::MatrixXd poses = Eigen::MatrixXd::Zero(bvh.num_frames, model.num_dof());
  const bool root_moves = HasPositionChannels(bvh.joints[0]);
  std::vector<Eigen::Vector3d> previous(n, Eigen::Vector3d::Zero());
  for (int f = 0; f < bvh.num_frames; ++f) {
    for (int i = 0; i < n; ++i) {
      const Link& link = model.link(i);
      int rotation_dof = link.first_dof;
      if (link.joint.type == JointType::kFree) {
        if (i == 0 && root_moves) {
          poses.block<1, 3>(f, link.first_dof) =
              (BvhJointTranslation(bvh, 0, f) * meters_per_unit).transpose();
        } else if (i > 0) {
          poses.block<1, 3>(f, link.first_dof) =
              ((BvhJointTranslation(bvh, i, f) - bvh.joints[i].offset) * meters_per_unit)
                  .transpose();
        }
        rotation_dof += 3;
      }
      const Eigen::Vector3d principal = LogSO3(BvhJointRotation(bvh, i, f));
      const Eigen::Vector3d r = f == 0 ? principal : NearestEquivalent(principal, previous[i]);
      previous[i] = r;
      poses.block<1, 3>(f, rotation_dof) = r.transpose();
    }
  }
  return poses;
}

Eigen::MatrixXd PoseFromBvhMotion(const BvhFile& bvh, const Model& model) {
  CheckStructure(bvh, model);
  const bool root_moves = HasPositionChannels(bvh.joints[0]);
  const std::vector<Eigen::Vector3d> rest = RestTranslations(bvh, BvhTranslationKinds(bvh));
  double model_length = 0;
  double bvh_length = 0;
  for (int i = 0; i < static_cast<int>(bvh.joints.size()); ++i) {
    if (i == 0 && root_moves) continue;  // its OFFSET is not in the model
    model_length += model.link(i).parent_from_joint.translation.norm();
    bvh_length += rest[i].norm();
  }
  if (!(bvh_length > 0) || !(model_length > 0)) {
    throw std::invalid_argument(
        "cannot recover meters_per_unit: the skeleton has no non-zero offset; pass it explicitly");
  }
  return PoseFromBvhMotion(bvh, model, model_length / bvh_length);
}

}  // namespace mc
