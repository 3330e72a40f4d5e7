#include "pipeline/subject/subject_links_only.h"

#include "core/util/error.h"

namespace mc {

LinksOnlyMarkers FindLinksOnlyMarkers(const SubjectTemplate& subject_template) {
  const Model& model = subject_template.model;
  LinksOnlyMarkers result;
  // A link is placed by the markers with offsets on it or below it (they move
  // its joint); through a fixed joint, by its parent's.
  std::vector<char> placed(model.num_links(), 0);
  std::vector<std::vector<std::string>> links_only(model.num_links());
  for (int m = 0; m < model.num_markers(); ++m) {
    const Marker& marker = model.marker(m);
    if (marker.weight <= 0) continue;
    if (subject_template.offset_known[m]) {
      ++result.markers_with_offsets;
      for (int l = marker.link; l >= 0; l = model.link(l).parent) placed[l] = 1;
    } else {
      result.markers.push_back(m);
      links_only[marker.link].push_back(marker.name);
    }
  }
  for (int l = 0; l < model.num_links(); ++l) {  // parents before children
    const Link& link = model.link(l);
    if (link.parent >= 0 && link.joint.type == JointType::kFixed && placed[link.parent])
      placed[l] = 1;
  }
  for (int l = 0; l < model.num_links(); ++l) {
    if (!links_only[l].empty() && !placed[l])
      result.unplaced_links.emplace_back(model.link(l).name, links_only[l]);
  }
  return result;
}

void CheckLinksOnlyStart(const SubjectTemplate& subject_template) {
  const LinksOnlyMarkers found = FindLinksOnlyMarkers(subject_template);
  const bool too_few = found.markers_with_offsets < kMinMarkersWithOffsets;
  if (found.markers.empty() || (!too_few && found.unplaced_links.empty())) return;
  const int total = found.markers_with_offsets + static_cast<int>(found.markers.size());
  std::string problem = "a calibration from unlabeled points cannot start from this marker set: " +
                        std::to_string(found.markers.size()) + " of its " + std::to_string(total) +
                        " markers give only their link (no offset), and the labeler's start " +
                        "search places only markers with an offset";
  if (too_few) {
    problem += "; " + std::to_string(found.markers_with_offsets) + " give an offset, at least " +
               std::to_string(kMinMarkersWithOffsets) + " are needed";
  }
  if (!found.unplaced_links.empty()) {
    problem += "; no marker with an offset on these links or below them places them: ";
    for (size_t i = 0; i < found.unplaced_links.size(); ++i) {
      const auto& [link, names] = found.unplaced_links[i];
      problem += (i ? ", " : "") + link + " (";
      for (size_t k = 0; k < names.size(); ++k) {
        if (k == 4) {
          problem += " and " + std::to_string(names.size() - 4) + " more";
          break;
        }
        problem += (k ? " " : "") + names[k];
      }
      problem += ")";
    }
  }
  throw InputError(
      subject_template.markers_source.empty() ? "(marker set)" : subject_template.markers_source,
      "markers", problem,
      "give rough offsets (a few cm are enough: the calibration fits them) for the markers on " +
          std::string(found.unplaced_links.empty() ? "enough links" : "those links") +
          " (offset: [x, y, z], metres in the link's frame), or calibrate from a labeled trial "
          "with --trial, which places links-only markers from their labels");
}

}  // namespace mc
