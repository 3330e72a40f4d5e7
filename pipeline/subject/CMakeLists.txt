# Subject calibration: a template's marker offsets and segment lengths fitted to trials
# (mc-calibrate subject; mc-label --auto-calibrate), from labels or from unlabeled points
# (subject_from_points: it runs the labeler).
find_package(Ceres REQUIRED)
mc_add_library(mc_pipeline_subject DEPS mc_pipeline_labeling mc_kinematics mc_geometry mc_formats_subject
               mc_formats_yaml mc_util Ceres::ceres)
