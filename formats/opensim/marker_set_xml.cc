#include "formats/opensim/marker_set_xml.h"

#include <cstdio>

#include "core/util/markup_text.h"

namespace mc {

std::string MarkerSetToOsimXml(const Model& model) {
  std::string out =
      "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\n"
      "\t<MarkerSet name=\"" +
      MarkupEscape(model.name.empty() ? "markerset" : model.name + "_markers") +
      "\">\n\t\t<objects>\n";
  char buffer[128];
  for (const Marker& marker : model.markers()) {
    const std::string& body = model.link(marker.link).name;
    const std::string frame = body == "ground" ? "/ground" : "/bodyset/" + body;
    std::snprintf(buffer, sizeof(buffer), "%.17g %.17g %.17g", marker.marker_in_link.x(),
                  marker.marker_in_link.y(), marker.marker_in_link.z());
    out += "\t\t\t<Marker name=\"" + MarkupEscape(marker.name) + "\">\n" +
           "\t\t\t\t<socket_parent_frame>" + MarkupEscape(frame) + "</socket_parent_frame>\n" +
           "\t\t\t\t<location>" + buffer + "</location>\n" +
           "\t\t\t\t<fixed>false</fixed>\n\t\t\t</Marker>\n";
  }
  out += "\t\t</objects>\n\t\t<groups />\n\t</MarkerSet>\n</OpenSimDocument>\n";
  return out;
}

}  // namespace mc
