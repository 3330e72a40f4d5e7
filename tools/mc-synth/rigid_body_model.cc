#include "tools/mc-synth/rigid_body_model.h"

#include "core/util/error.h"

namespace mc {

Model RigidBodyModel(const std::string& name, const std::vector<std::string>& marker_names,
                     const std::vector<Eigen::Vector3d>& marker_in_link) {
  MC_CHECK(marker_names.size() == marker_in_link.size())
      << marker_names.size() << " names for " << marker_in_link.size() << " markers";
  Model model;
  model.name = name;
  Link link;
  link.name = name;
  link.joint.type = JointType::kFree;
  model.AddLink(link);
  for (size_t i = 0; i < marker_names.size(); ++i) {
    Marker marker;
    marker.name = marker_names[i];
    marker.link = 0;
    marker.marker_in_link = marker_in_link[i];
    model.AddMarker(marker);
  }
  return model;
}

}  // namespace mc
