# OpenSim files: .osim models, IK setup XML, .mot motions, MarkerSet XML.
mc_add_library(mc_formats_opensim DEPS mc_kinematics mc_formats_xml mc_formats_yaml mc_formats_subject
               mc_formats_trc)
