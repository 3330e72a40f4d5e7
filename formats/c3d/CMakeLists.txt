# C3D (c3d.org) reading and writing.
mc_add_library(mc_formats_c3d DEPS mc_util Eigen3::Eigen)
