#pragma once

// The starting point of a subject calibration: a template skeleton (a model
// YAML or a BVH file) with a marker set attached, in which a marker may leave
// out its offset (then the data place it).

#include <string>
#include <vector>

#include "core/kinematics/model.h"

namespace mc {

struct SubjectTemplate {
  Model model;  // the template with the marker set's markers
  // Per model marker: whether the template or marker set gave its offset
  // (else it is zero until the data place it).
  std::vector<char> offset_known;
  // Where the markers came from, for messages: the marker set's file (or
  // source name), else the template's; empty when built in code.
  std::string markers_source;
};

// Reads TEMPLATE (*.yaml: mc.model; *.bvh: ModelFromBvh with world_up z and
// bvh_meters_per_unit) and, when markers_path is not empty, attaches that
// marker set (mc.markerset, where `offset` may be absent). Throws InputError
// naming the file and line for a bad file, a marker on a link the template
// lacks, or a template without markers and no marker set.
SubjectTemplate LoadSubjectTemplate(const std::string& template_path,
                                    const std::string& markers_path, double bvh_meters_per_unit);

// The marker-set part alone (replaces template->model's markers).
void ReadSubjectMarkerSet(const std::string& path, SubjectTemplate* subject_template);
void ParseSubjectMarkerSet(const std::string& text, const std::string& source_name,
                           SubjectTemplate* subject_template);

}  // namespace mc
