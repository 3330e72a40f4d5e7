#pragma once

// Rotations of a link frame that no marker data can see. Turning a link's
// frame by G about its origin while its markers' offsets turn by G^-1 leaves
// every marker where it was, whenever the link's own joint can absorb the
// turn (a ball joint any turn, a hinge one about its axis, a universal one
// about its second axis) and its children can too: a moving child's joint
// centre must stay (G about the line to it) and its joint must absorb the
// turn (ball: any; hinge: about its axis; universal: about its first axis).
// A link's rigid attachments (fixed joints) turn with it; their markers are
// re-expressed. Such a turn is the zero of the joint: the data cannot give
// it, the template's prior keeps it (e.g. the foot's zero about the ankle
// hinge, the hand's about the wrist, the head-and-neck body about the neck
// ball joint when only the head has markers).

#include <Eigen/Core>
#include <vector>

#include "core/geometry/rigid3.h"
#include "core/kinematics/model.h"

namespace mc {

struct LinkGauge {
  // The link whose frame turns: the link itself, or for a link with a fixed
  // joint its nearest ancestor with a moving joint (-1: none).
  int frame_link = -1;
  // frame_link_from_link: where this link sits in frame_link's frame.
  Rigid3d frame_from_link;
  // Orthonormal axes (frame_link's frame) of the unobservable turns: 0, 1
  // or 3 columns.
  Eigen::Matrix<double, 3, Eigen::Dynamic> axes;
};

// Per link of the model (markers decide which children constrain a turn).
std::vector<LinkGauge> UnobservableLinkRotations(const Model& model);

}  // namespace mc
