# TRC (Motion Analysis / OpenSim marker trajectories) reading and writing.
mc_add_library(mc_formats_trc DEPS mc_util Eigen3::Eigen)
