#pragma once

// Subject model files (YAML, `format: mc.model`) and marker sets (YAML,
// `format: mc.markerset`), as documented in formats/SPEC.md.
//
// Reading is strict: every mistake (unknown parent, a cycle, a parent defined
// after its child, duplicate names, a zero axis, a marker on an unknown link, a
// missing field, a wrong type, a wrong number of values, lower limit above
// upper, a second root, an unknown joint type, an unknown key, a wrong format,
// a newer format_version) throws mc::InputError naming the file and the line.
// Writing is exact: ParseModelYaml(ModelToYaml(m)) reproduces m to ~1e-15.

#include <string>
#include <vector>

#include "core/kinematics/model.h"

namespace mc {

// Reads a model file; `path` names the file in errors.
Model ReadModelFile(const std::string& path);
// The same, with the file's decoys (below) from the same parse.
Model ReadModelFile(const std::string& path, std::vector<Marker>* decoys);
// Parses model YAML text; `source_name` stands for the file in errors (stage
// files embed the model text and re-parse it with their own name).
Model ParseModelYaml(const std::string& text, const std::string& source_name);
// The model as mc.model YAML (angle_unit deg), markers included.
std::string ModelToYaml(const Model& model);
// Writes ModelToYaml(model) atomically.
void WriteModelFile(const std::string& path, const Model& model);

// Decoys (the model file's optional `decoys:` list, formats/SPEC.md): points
// that move rigidly with a link but are no marker (a rigid body's extra
// marker, a system's virtual point), found by mc-calibrate subject in a
// labeled trial. The labeler gives each a slot of its own so that no marker
// takes its point; they are never labeled, solved or exported. Checked by
// ParseModelYaml, returned (as markers on `model`'s links) by these.
std::vector<Marker> ReadModelDecoys(const std::string& path, const Model& model);
std::vector<Marker> ParseModelDecoys(const std::string& text, const std::string& source_name,
                                     const Model& model);
// The `decoys:` list to append to ModelToYaml's text ("" when none).
std::string DecoysToYaml(const Model& model, const std::vector<Marker>& decoys);

// Replaces the model's markers with those of a marker set. On error the
// model is left unchanged.
void ReadMarkerSetFile(const std::string& path, Model* model);
void ParseMarkerSetYaml(const std::string& text, const std::string& source_name, Model* model);
// The model's markers as an mc.markerset file.
std::string MarkerSetToYaml(const Model& model);
void WriteMarkerSetFile(const std::string& path, const Model& model);

}  // namespace mc
