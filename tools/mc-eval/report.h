#pragma once

// The two faces of a score: a few human lines (units in the text) and flat
// JSON members (units in the key names; rates are fractions 0..1; NaN, "no
// value", is null).

#include <string>

#include "core/util/json_object.h"
#include "tools/mc-eval/score_centroids.h"
#include "tools/mc-eval/score_labels.h"
#include "tools/mc-eval/score_points.h"
#include "tools/mc-eval/score_pose.h"

namespace mc {

// The score's lines, each ending in '\n'.
std::string FormatTable(const CentroidScore& score);
std::string FormatTable(const PointScore& score);
std::string FormatTable(const LabelScore& score);
std::string FormatTable(const PoseScore& score);
std::string FormatTable(const LabelAgreement& score);

// Adds the score's members to `json` (after whatever it holds).
void AppendJson(const CentroidScore& score, JsonObject* json);
void AppendJson(const PointScore& score, JsonObject* json);
void AppendJson(const LabelScore& score, JsonObject* json);
// Per joint: "joint_rms_deg.<link>" and "joint_max_deg.<link>".
void AppendJson(const PoseScore& score, JsonObject* json);
void AppendJson(const LabelAgreement& score, JsonObject* json);

// Number formatting of the table: `digits` decimals, "n/a" for NaN; a
// percentage of a fraction with one decimal (two significant digits below
// 0.1 %, so that a small nonzero rate never reads as 0.0 %).
std::string FormatNumber(double value, int digits = 3);
std::string FormatPercent(double fraction);

}  // namespace mc
