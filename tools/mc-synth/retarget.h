#pragma once

// Retargeting of recorded motion (a BVH skeleton's poses) onto a project model
// (human41, human115) by a link-name mapping (`mc.retarget` YAML, e.g.
// models/cmu_bvh_to_human41.retarget.yaml), so that real human motion drives
// the models mc-label and mc-solve are meant for.
//
// Method: every mapped model link takes the world orientation of its source
// segment, relative to the rest poses: target(t) = source(t) * O, with O fixed
// so that at the source's rest pose the model link points along the source
// segment (the model's rest segment direction turned onto the source's by the
// shortest rotation; links without an aim keep their parent's correction).
// The source is first turned about the vertical so that its hips' left-right
// line matches the model's. Links are solved root first; each joint takes
// what its type allows of the rotation relative to its (already solved)
// parent, so that errors of a constrained parent are not passed on: ball and
// free joints exactly, a hinge the twist about its axis, a universal joint the
// two angles nearest in rotation; then its limits are applied. Unmapped links
// keep their default coordinates. The root's translation is the source's
// scaled by the ratio of the hip heights (root above the named foot link).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/kinematics/model.h"

namespace mc {

struct RetargetMap {
  struct LinkMapping {
    std::string link;    // the target model's link
    std::string source;  // the source skeleton's link whose world orientation it takes
    // The child link whose joint the segment runs to, in the target and the
    // source; empty: the only child (if there is one), else no aim.
    std::string aim, source_aim;
    std::string place;  // "line N" in the file, for messages
  };
  std::string path;  // the file, for messages
  std::vector<LinkMapping> links;
  std::string left_hip, right_hip;  // target links whose sources set the facing
  std::string foot;                 // target link: hip height = root above it
};

// Reads an mc.retarget YAML; InputError naming the file and line on mistakes.
RetargetMap ReadRetargetFile(const std::string& path);

struct RetargetSummary {
  int frames = 0;
  int mapped_links = 0;
  std::vector<std::string> skipped;  // mapped links the target model lacks
  int64_t clamped = 0;               // coordinate-frames moved into their limits
  double scale = 1;                  // root translation scale (hip heights)
};

// The source motion (rows = frames, the source model's coordinates) as the
// target model's motion. Throws InputError (the map's file and line) when a
// source link or aim is absent or the target's root is not a free joint.
Eigen::MatrixXd RetargetMotion(const Model& source, const Eigen::MatrixXd& source_motion,
                               const Model& target, const RetargetMap& map,
                               RetargetSummary* summary = nullptr);

}  // namespace mc
