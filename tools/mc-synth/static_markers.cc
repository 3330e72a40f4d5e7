#include "tools/mc-synth/static_markers.h"

#include "tools/mc-synth/rigid_body_model.h"

namespace mc {

Model StaticMarkersModel(const FloorFrame& floor) {
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> positions;
  for (const FloorMarker& m : floor.markers) {
    names.push_back(m.name);
    positions.push_back(m.position_in_world);
  }
  return RigidBodyModel("floor_frame", names, positions);
}

}  // namespace mc
