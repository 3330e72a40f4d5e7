mc_add_test(centroid DEPS mc_centroid_lib mc_synth_lib mc_eval_lib mc_formats_stage
            mc_formats_hdf5)
