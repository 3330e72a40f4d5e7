mc_add_library(mc_formats_yaml DEPS mc_util Eigen3::Eigen mc_yaml_cpp)
