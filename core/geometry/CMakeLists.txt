mc_add_library(mc_geometry DEPS mc_util Eigen3::Eigen)
