mc_add_test(formats_c3d DEPS mc_formats_c3d)
