mc_add_library(mc_formats_stage DEPS mc_formats_hdf5 Eigen3::Eigen)
