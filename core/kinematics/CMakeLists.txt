mc_add_library(mc_kinematics DEPS mc_geometry)
