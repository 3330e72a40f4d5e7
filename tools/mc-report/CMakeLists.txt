# mc-report embeds its page script: three.js and OrbitControls (npm, versions
# pinned in web/package-lock.json) with the viewer and plots of web/src,
# bundled by esbuild into one IIFE at build time (web/bundle.cmake). The only
# download is `npm ci` into web/node_modules (scripts/install-deps runs it; the
# build runs it when node_modules is missing or older than the lock file).
find_program(MC_NODE node)
find_program(MC_NPM npm)
if(NOT MC_NODE OR NOT MC_NPM)
  message(WARNING "mc-report is not built: it needs node and npm to bundle its page script "
                  "(three.js). Install them with scripts/install-deps (Debian: nodejs npm).")
  return()
endif()

set(web_dir ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(bundle ${CMAKE_CURRENT_BINARY_DIR}/report_bundle.js)
set(bundle_header ${PROJECT_BINARY_DIR}/generated/mocap/report_bundle.h)
file(GLOB web_sources CONFIGURE_DEPENDS ${web_dir}/src/*)
add_custom_command(
  OUTPUT ${bundle} ${bundle_header}
  COMMAND ${CMAKE_COMMAND} -DNODE=${MC_NODE} -DNPM=${MC_NPM} -DWEB_DIR=${web_dir}
          -DBUNDLE=${bundle} -DHEADER=${bundle_header} -P ${web_dir}/bundle.cmake
  DEPENDS ${web_sources} ${web_dir}/package.json ${web_dir}/package-lock.json
          ${web_dir}/bundle.cmake
  COMMENT "mc-report: bundling the page script (three.js + web/src) with esbuild"
  VERBATIM)
add_custom_target(mc_report_bundle DEPENDS ${bundle} ${bundle_header})

mc_add_tool(mc-report DEPS mc_formats_stage mc_formats_subject mc_formats_calibration mc_formats_yaml
            mc_kinematics mc_util ZLIB::ZLIB)
add_dependencies(mc_report_lib mc_report_bundle)
# web_bundle.cc assembles the bundle's bytes in (.incbin); it includes the
# generated header, whose SHA-256 of the bundle tells ccache when they changed.
set_source_files_properties(web_bundle.cc PROPERTIES
  COMPILE_DEFINITIONS "MC_REPORT_BUNDLE_PATH=\"${bundle}\""
  OBJECT_DEPENDS "${bundle};${bundle_header}")
