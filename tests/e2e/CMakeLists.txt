mc_add_test(e2e DEPS mc_formats_stage)
