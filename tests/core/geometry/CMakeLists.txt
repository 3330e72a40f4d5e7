mc_add_test(geometry DEPS mc_geometry)
