# Model and marker-set YAML, BVH.
mc_add_library(mc_formats_subject DEPS mc_kinematics mc_formats_yaml)
