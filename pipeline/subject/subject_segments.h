#pragma once

// Segment lengths as calibration parameters. A link's segment is the offset
// of its joint in the parent's frame (parent_from_joint.translation, the BVH
// OFFSET): the bone from the parent's joint to this one. Each such offset
// gets a scale (1 = the template's length); with `symmetric`, a left link
// and its right twin share one. The direction of each offset stays the
// template's.

#include <string>
#include <vector>

#include "core/kinematics/model.h"

namespace mc {

struct SegmentScales {
  // Per link: its scale's index, or -1 (the root, and zero-length offsets:
  // nothing to scale).
  std::vector<int> link_scale;
  // Per scale: the links it scales (one, or a left/right pair) and a name
  // ("knee_l", or "knee_l+knee_r").
  std::vector<std::vector<int>> scale_links;
  std::vector<std::string> scale_names;

  int num_scales() const { return static_cast<int>(scale_links.size()); }
};

// The name of a link's mirror twin by the usual conventions ("_l"/"_r"
// suffixes, "Left"/"Right", "left"/"right", "L"/"R" before a capital,
// "l"/"r" before a lower-case letter), or "" when the model has none.
std::string MirrorLinkName(const Model& model, const std::string& name);
// The same for a marker ("LWRA" -> "RWRA").
std::string MirrorMarkerName(const Model& model, const std::string& name);

SegmentScales MakeSegmentScales(const Model& model, bool symmetric);

// `base` with every scaled offset multiplied by its scale (and each link's
// capsule by the mean scale of its children's offsets), into *model, which
// must have base's structure (copy it first). Markers are left alone.
void ApplySegmentScales(const Model& base, const SegmentScales& segments,
                        const std::vector<double>& scales, Model* model);

}  // namespace mc
