# Model and marker-set YAML, BVH. The YAML field helpers live in
# mc_formats_calibration (formats/calibration/yaml_fields.h), the lower library.
mc_add_library(mc_formats_subject DEPS mc_kinematics mc_formats_calibration yaml-cpp)
