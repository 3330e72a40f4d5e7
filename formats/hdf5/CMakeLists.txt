mc_add_library(mc_formats_hdf5 DEPS mc_util HDF5::HDF5 ZLIB::ZLIB)
