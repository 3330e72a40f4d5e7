mc_add_test(eval DEPS mc_eval_lib)
