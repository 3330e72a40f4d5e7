mc_add_library(mc_formats_calibration DEPS mc_geometry yaml-cpp)
