mc_add_library(mc_formats_xml DEPS mc_util)
