# One library per file family; stage files hold the model and calibration as
# YAML text, so the HDF5 side and the text side do not depend on each other.
add_subdirectory(yaml)
add_subdirectory(hdf5)
add_subdirectory(stage)
add_subdirectory(subject)
add_subdirectory(calibration)
add_subdirectory(c3d)
add_subdirectory(trc)
add_subdirectory(xml)
add_subdirectory(opensim)
