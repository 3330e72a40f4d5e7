mc_add_test(formats_hdf5 DEPS mc_formats_hdf5)
