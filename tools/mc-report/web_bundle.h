#pragma once

#include <string_view>

namespace mc {

// The page script (three.js, its OrbitControls and the report's viewer and
// plots from web/src), bundled by esbuild at build time and linked into the
// tool, so that mc-report needs nothing beside itself at run time.
std::string_view ReportPageScript();

}  // namespace mc
