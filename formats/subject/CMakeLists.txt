mc_add_library(mc_formats_subject DEPS mc_kinematics yaml-cpp)
