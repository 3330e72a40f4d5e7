mc_add_test(formats_yaml DEPS mc_formats_yaml)
