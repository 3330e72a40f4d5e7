#pragma once

// The self-contained report page: the summary, camera table and file list as
// static HTML (readable without scripts), the containers the page's script
// fills (viewer, plots), the data (JSON + blob) and the script itself inlined.

#include <string>
#include <string_view>

#include "tools/mc-report/trial_figures.h"
#include "tools/mc-report/trial_inputs.h"

namespace mc {

// `text` with & < > " escaped for HTML text and attribute values.
std::string HtmlEscape(std::string_view text);
// Script text safe inside a <script> element: every "</" becomes "<\/", so
// "</script" cannot end it early.
std::string ScriptEscape(std::string_view text);
// JSON text safe inside a <script> element: every '<' becomes \u003c.
std::string JsonScriptEscape(std::string_view json);

// The whole page. `data_json` and `blob_base64` come from BuildViewerData and
// the BlobWriter; `script` is the bundled page script (web/).
std::string RenderReportPage(const TrialInputs& inputs, const TrialFigures& figures,
                             std::string_view data_json, std::string_view blob_base64,
                             std::string_view script);

}  // namespace mc
