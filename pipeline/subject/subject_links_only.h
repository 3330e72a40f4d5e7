#pragma once

// Links-only markers (a marker set that gives a marker's link but leaves its
// offset out) in a calibration from unlabeled points: the labeler's start
// search and tracker need every marker they label at a rough place on its
// link, so only the markers with offsets can start. Those must be enough to
// place the body: at least kMinMarkersWithOffsets of them, and every link
// that carries a links-only marker placed by a marker with an offset on it
// or on a link below it (or, through a fixed joint, on its parent). A link
// no such marker places has its joint free of every labeled point, so the
// points of its links-only markers could not be told from any other point.

#include <string>
#include <vector>

#include "pipeline/subject/subject_template.h"

namespace mc {

inline constexpr int kMinMarkersWithOffsets = 6;

struct LinksOnlyMarkers {
  std::vector<int> markers;         // links-only markers (weight > 0, no offset)
  int markers_with_offsets = 0;     // weighted markers with an offset
  // Links carrying links-only markers that no marker with an offset places,
  // each with those markers' names.
  std::vector<std::pair<std::string, std::vector<std::string>>> unplaced_links;
};

LinksOnlyMarkers FindLinksOnlyMarkers(const SubjectTemplate& subject_template);

// Throws InputError naming the marker-set file (or the template where the
// set came with it), the links that lack offsets and what to do, when the
// markers with offsets cannot start a calibration from unlabeled points.
void CheckLinksOnlyStart(const SubjectTemplate& subject_template);

}  // namespace mc
