mc_add_test(kinematics DEPS mc_kinematics)
