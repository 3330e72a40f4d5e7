mc_add_test(util DEPS mc_util)
