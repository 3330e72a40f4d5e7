#include "pipeline/subject/subject_segments.h"

#include <cctype>

namespace mc {
namespace {

constexpr double kMinSegmentLength = 1e-9;  // m: shorter offsets are not scaled

bool IsUpper(char c) { return std::isupper(static_cast<unsigned char>(c)) != 0; }
bool IsLower(char c) { return std::islower(static_cast<unsigned char>(c)) != 0; }

// Candidate mirror names, most specific convention first.
std::vector<std::string> MirrorCandidates(const std::string& name) {
  std::vector<std::string> out;
  auto swap_suffix = [&](const char* a, const char* b) {
    const size_t n = std::string(a).size();
    if (name.size() > n && name.compare(name.size() - n, n, a) == 0) {
      out.push_back(name.substr(0, name.size() - n) + b);
    }
  };
  auto swap_prefix = [&](const std::string& a, const std::string& b) {
    if (name.size() > a.size() && name.compare(0, a.size(), a) == 0) {
      out.push_back(b + name.substr(a.size()));
    }
  };
  swap_suffix("_l", "_r");
  swap_suffix("_r", "_l");
  swap_suffix("_L", "_R");
  swap_suffix("_R", "_L");
  swap_prefix("Left", "Right");
  swap_prefix("Right", "Left");
  swap_prefix("left", "right");
  swap_prefix("right", "left");
  if (name.size() > 1 && (name[0] == 'L' || name[0] == 'R') && IsUpper(name[1])) {
    out.push_back(std::string(1, name[0] == 'L' ? 'R' : 'L') + name.substr(1));
  }
  if (name.size() > 1 && (name[0] == 'l' || name[0] == 'r') && IsLower(name[1])) {
    out.push_back(std::string(1, name[0] == 'l' ? 'r' : 'l') + name.substr(1));
  }
  return out;
}

}  // namespace

std::string MirrorLinkName(const Model& model, const std::string& name) {
  for (const std::string& candidate : MirrorCandidates(name)) {
    if (candidate != name && model.FindLink(candidate) >= 0) return candidate;
  }
  return "";
}

std::string MirrorMarkerName(const Model& model, const std::string& name) {
  for (const std::string& candidate : MirrorCandidates(name)) {
    if (candidate != name && model.FindMarker(candidate) >= 0) return candidate;
  }
  return "";
}

SegmentScales MakeSegmentScales(const Model& model, bool symmetric) {
  SegmentScales segments;
  segments.link_scale.assign(model.num_links(), -1);
  for (int l = 1; l < model.num_links(); ++l) {
    const Link& link = model.link(l);
    if (link.parent < 0 || segments.link_scale[l] >= 0) continue;
    if (link.parent_from_joint.translation.norm() < kMinSegmentLength) continue;
    std::vector<int> links = {l};
    std::string name = link.name;
    if (symmetric) {
      const int twin = model.FindLink(MirrorLinkName(model, link.name));
      if (twin > l && segments.link_scale[twin] < 0 &&
          model.link(twin).parent_from_joint.translation.norm() >= kMinSegmentLength) {
        links.push_back(twin);
        name += "+" + model.link(twin).name;
      }
    }
    for (int member : links) segments.link_scale[member] = segments.num_scales();
    segments.scale_links.push_back(links);
    segments.scale_names.push_back(name);
  }
  return segments;
}

void ApplySegmentScales(const Model& base, const SegmentScales& segments,
                        const std::vector<double>& scales, Model* model) {
  for (int l = 0; l < base.num_links(); ++l) {
    const int s = segments.link_scale[l];
    model->mutable_link(l).parent_from_joint.translation =
        base.link(l).parent_from_joint.translation * (s >= 0 ? scales[s] : 1.0);
    double sum = 0;
    int count = 0;
    for (int child : base.Children(l)) {
      if (segments.link_scale[child] < 0) continue;
      sum += scales[segments.link_scale[child]];
      ++count;
    }
    const double capsule_scale = count > 0 ? sum / count : 1.0;
    model->mutable_link(l).capsule.start = base.link(l).capsule.start * capsule_scale;
    model->mutable_link(l).capsule.end = base.link(l).capsule.end * capsule_scale;
  }
}

}  // namespace mc
