# Labeling unlabeled points with a subject model (mc-label; mc-calibrate subject --points).
mc_add_library(mc_pipeline_labeling DEPS mc_kinematics mc_formats_stage mc_formats_calibration mc_util)
