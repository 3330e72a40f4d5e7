mc_add_tool(mc-export DEPS mc_kinematics mc_formats_stage mc_formats_subject mc_formats_c3d
            mc_formats_opensim)
