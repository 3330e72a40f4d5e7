#pragma once

// BVH clips in the layouts of files from the wild, made here (no file of
// another source is copied): position channels on joints below the root,
// constant or animated, a rotation order per joint, and the whole-body motion
// in a child "Hips" under a static root. Deterministic for a seed; smooth
// sinusoidal motion with large rotations (up to ~170 degrees).
//
//   kGameStudio: a static "Root" (6 channels, all zero) above a "Hips" that
//     carries the body's translation; every joint has 6 channels, their
//     positions constant at the OFFSET except a stretching spine and
//     shrugging collars (animated). Rotation orders vary per joint.
//   kMotionBuilder: "Hips" is the root; every joint has 6 channels, all
//     constant: most equal to the OFFSET, the legs' a constant other than it.
//   kAnimatedEverywhere: every joint's position channels animated around its
//     OFFSET (a squash-and-stretch rig), tabs and CRLF line ends, no final
//     newline, a long Frame Time.

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace mc::test {

enum class BvhClipLayout { kGameStudio, kMotionBuilder, kAnimatedEverywhere };

namespace bvh_clips_detail {

struct ClipJoint {
  const char* name;
  int parent;
  double offset[3];
  const char* rotation_order;  // e.g. "ZXY"
};

// A 16-joint body (centimetres, Y-up, facing +Z).
inline const std::vector<ClipJoint>& Body() {
  static const std::vector<ClipJoint> joints = {
      {"Hips", -1, {0, 95, 0}, "ZXY"},         {"Spine", 0, {0, 10, -1}, "ZYX"},
      {"Chest", 1, {0, 25, 0}, "YXZ"},         {"Neck", 2, {0, 20, 1}, "ZXY"},
      {"Head", 3, {0, 10, 2}, "XYZ"},          {"LeftCollar", 2, {4, 17, 0}, "ZXY"},
      {"LeftArm", 5, {14, 0, 0}, "XZY"},       {"LeftForeArm", 6, {28, 0, 0}, "YZX"},
      {"RightCollar", 2, {-4, 17, 0}, "ZXY"},  {"RightArm", 8, {-14, 0, 0}, "XZY"},
      {"RightForeArm", 9, {-28, 0, 0}, "YZX"}, {"LeftUpLeg", 0, {9, -5, 0}, "ZYX"},
      {"LeftLeg", 11, {0, -42, 1}, "XYZ"},     {"LeftFoot", 12, {0, -40, -2}, "ZXY"},
      {"RightUpLeg", 0, {-9, -5, 0}, "ZYX"},   {"RightLeg", 14, {0, -42, 1}, "XYZ"},
  };
  return joints;
}

inline double Wave(unsigned seed, int joint, int channel, double t, double amplitude) {
  const double phase = 0.37 * seed + 1.3 * joint + 2.1 * channel;
  const double frequency = 0.5 + 0.13 * ((joint * 7 + channel * 3 + seed) % 11);
  return amplitude * std::sin(2 * M_PI * frequency * t + phase);
}

inline void Put(double value, std::string* out) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), " %.6f", value);
  out->append(buffer);
}

}  // namespace bvh_clips_detail

inline std::string MakeBvhClip(BvhClipLayout layout, int frames, unsigned seed = 1) {
  using namespace bvh_clips_detail;
  const std::vector<ClipJoint>& body = Body();
  const bool static_root = layout == BvhClipLayout::kGameStudio;
  const char* tab = layout == BvhClipLayout::kAnimatedEverywhere ? "\t" : "  ";
  // Whether joint j's position channels move, and a constant other than the OFFSET.
  auto animated = [&](int j) {
    const std::string name = body[j].name;
    if (layout == BvhClipLayout::kAnimatedEverywhere) return true;
    if (layout == BvhClipLayout::kMotionBuilder) return j == 0;
    return j == 0 || name == "Spine" || name == "Chest" || name.find("Collar") != std::string::npos;
  };
  auto shifted = [&](int j) {
    return layout == BvhClipLayout::kMotionBuilder &&
           std::string(body[j].name).find("Leg") != std::string::npos;
  };
  auto channels = [](const char* order) {
    std::string text = "CHANNELS 6 Xposition Yposition Zposition";
    for (int i = 0; i < 3; ++i) text += std::string(" ") + order[i] + "rotation";
    return text;
  };

  std::string text = "HIERARCHY\n";
  int depth = 0;
  auto line = [&](const std::string& s) {
    for (int i = 0; i < depth; ++i) text += tab;
    text += s + "\n";
  };
  if (static_root) {
    line("ROOT Root");
    line("{");
    ++depth;
    line("OFFSET 0.000000 0.000000 0.000000");
    line(channels("ZYX"));
  }
  // Depth first: the table lists children after parents, siblings in order.
  std::vector<int> open;
  auto close_to = [&](int parent) {
    while (!open.empty() && open.back() != parent) {
      --depth;
      line("}");
      open.pop_back();
    }
  };
  for (size_t j = 0; j < body.size(); ++j) {
    const ClipJoint& joint = body[j];
    close_to(joint.parent);
    const bool root = joint.parent < 0 && !static_root;
    line(std::string(root ? "ROOT " : "JOINT ") + joint.name);
    line("{");
    ++depth;
    char offset[96];
    std::snprintf(offset, sizeof(offset), "OFFSET %.6f %.6f %.6f", joint.offset[0], joint.offset[1],
                  joint.offset[2]);
    line(offset);
    line(channels(joint.rotation_order));
    bool leaf = true;
    for (size_t k = j + 1; k < body.size(); ++k) leaf &= body[k].parent != static_cast<int>(j);
    if (leaf) {
      line("End Site");
      line("{");
      ++depth;
      line("OFFSET 0.000000 -6.000000 4.000000");
      --depth;
      line("}");
    }
    open.push_back(static_cast<int>(j));
  }
  close_to(-1);
  if (static_root) {
    --depth;
    line("}");
  }
  text += "MOTION\nFrames: " + std::to_string(frames) + "\n";
  text += "Frame Time: 0.0333333333333333333\n";
  for (int f = 0; f < frames; ++f) {
    const double t = f / 30.0;
    std::string row;
    if (static_root) {
      for (int c = 0; c < 6; ++c) Put(0, &row);
    }
    for (size_t j = 0; j < body.size(); ++j) {
      const ClipJoint& joint = body[j];
      for (int a = 0; a < 3; ++a) {
        double value = joint.offset[a] + (shifted(j) ? 1.5 : 0);
        if (animated(j)) {
          value += j == 0 ? (a == 2 ? 120 * t - 60 : 0) + Wave(seed, 0, a, t, a == 1 ? 4 : 15)
                          : Wave(seed, j, a, t, 3);
        }
        Put(value, &row);
      }
      for (int a = 0; a < 3; ++a) {
        const double amplitude = j == 0 ? 170 : (j % 3 == 0 ? 100 : 45);
        Put(Wave(seed, static_cast<int>(j), 3 + a, t, amplitude), &row);
      }
    }
    text += row.substr(1) + "\n";
  }
  if (layout == BvhClipLayout::kAnimatedEverywhere) {
    std::string crlf;
    for (char c : text) {
      if (c == '\n') crlf += '\r';
      crlf += c;
    }
    crlf.resize(crlf.size() - 2);  // no final line end
    return crlf;
  }
  return text;
}

}  // namespace mc::test
