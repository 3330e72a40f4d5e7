mc_add_test(export DEPS mc_export_lib mc_synth_lib mc_kinematics mc_formats_stage mc_formats_subject
             mc_formats_c3d mc_formats_trc)
