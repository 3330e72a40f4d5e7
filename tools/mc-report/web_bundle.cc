#include "tools/mc-report/web_bundle.h"

#include "mocap/report_bundle.h"  // the bundle's hash: rebuilt (and re-cached) when it changes

// The bundle's bytes, assembled into the object file (MC_REPORT_BUNDLE_PATH:
// the esbuild output, a build product; CMake makes this file depend on it).
#ifndef MC_REPORT_BUNDLE_PATH
#error "MC_REPORT_BUNDLE_PATH must name the bundled page script (tools/mc-report/CMakeLists.txt)"
#endif

asm(".section .rodata\n"
    ".balign 16\n"
    "mc_report_bundle_begin:\n"
    ".incbin \"" MC_REPORT_BUNDLE_PATH
    "\"\n"
    "mc_report_bundle_end:\n"
    ".byte 0\n"
    ".balign 8\n"
    "mc_report_bundle_size:\n"
    ".quad mc_report_bundle_end - mc_report_bundle_begin\n"
    ".text\n");

// The hash in the object too, so that a compiler cache that hashes the
// preprocessed source sees the bundle change.
extern "C" const char mc_report_bundle_sha256[] = MC_REPORT_BUNDLE_SHA256;
extern "C" const char mc_report_bundle_begin[];
extern "C" const unsigned long long mc_report_bundle_size;

namespace mc {

std::string_view ReportPageScript() {
  return std::string_view(mc_report_bundle_begin, mc_report_bundle_size);
}

}  // namespace mc
