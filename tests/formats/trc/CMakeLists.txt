mc_add_test(formats_trc DEPS mc_formats_trc)
