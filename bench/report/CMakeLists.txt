# mc-report in a real browser: how fast a 60 s, 10-camera, 40-marker trial's
# page opens and plays in headless Chromium, against a 1 s trial's page (the
# fixed cost of the browser and its software WebGL) in the same run. A script
# around mc-synth, mc-report and the test's DevTools driver; run
# build/bin/report_bench --help.
if(TARGET mc-report AND TARGET mc-synth)
  set(MC_SOURCE_DIR ${PROJECT_SOURCE_DIR})
  configure_file(report_bench.sh ${PROJECT_BINARY_DIR}/bin/report_bench @ONLY)
endif()
