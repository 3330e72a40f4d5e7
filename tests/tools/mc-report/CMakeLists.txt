if(TARGET mc_report_lib)
  mc_add_test(report DEPS mc_report_lib mc_synth_lib mc_formats_stage ZLIB::ZLIB)
endif()
