# mc-record over Aravis GigE Vision fake cameras on loopback (tools/mc-fake-cameras).
# Needs root for `ip addr add 127.0.0.N/32 dev lo`; the tests skip without it.
if(TARGET mc_record_lib AND TARGET mc-fake-cameras)
  # Alone: fake cameras answer software triggers in real time, and images that
  # arrive several frame periods late under a fully loaded CPU count as lost.
  mc_add_test(e2e_record DEPS mc_record_lib mc_formats_stage mc_formats_calibration
              TEST_PROPERTIES RUN_SERIAL TRUE)
endif()
