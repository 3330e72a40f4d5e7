#pragma once

// What the page's viewer and plots draw, as one JSON object whose large
// arrays live in the binary blob (blob_writer.h). Positions are quantised to
// int16 millimetres (missing: -32768), enough for the eye; every figure
// the summary states is computed from the files at full precision
// (trial_figures.h). The page's script (web/src) documents the layout it reads.

#include <string>

#include "tools/mc-report/blob_writer.h"
#include "tools/mc-report/trial_figures.h"
#include "tools/mc-report/trial_inputs.h"

namespace mc {

inline constexpr int16_t kMissingMm = -32768;

std::string BuildViewerData(const TrialInputs& inputs, const TrialFigures& figures,
                            BlobWriter* blob);

}  // namespace mc
