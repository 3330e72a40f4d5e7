find_package(Ceres REQUIRED)
mc_add_tool(mc-solve DEPS mc_kinematics mc_formats_stage mc_formats_subject mc_formats_opensim Ceres::ceres)
