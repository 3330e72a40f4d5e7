mc_add_tool(mc-import DEPS mc_formats_c3d mc_formats_trc mc_formats_stage mc_formats_subject
            mc_formats_opensim)
