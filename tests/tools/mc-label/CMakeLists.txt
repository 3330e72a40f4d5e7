mc_add_test(label DEPS mc_label_lib mc_synth_lib mc_eval_lib mc_kinematics mc_formats_stage
            mc_formats_subject)
target_link_libraries(label_allocation_test PRIVATE mc_test_allocation_counter)
