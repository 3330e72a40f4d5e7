#include "tools/mc-synth/static_markers.h"

namespace mc {

Model StaticMarkersModel(const FloorFrame& floor) {
  Model model;
  model.name = "floor_frame";
  Link link;
  link.name = "floor_frame";
  link.joint.type = JointType::kFree;
  model.AddLink(link);
  for (const FloorMarker& m : floor.markers) {
    Marker marker;
    marker.name = m.name;
    marker.link = 0;
    marker.marker_in_link = m.position_in_world;
    model.AddMarker(marker);
  }
  return model;
}

}  // namespace mc
