mc_add_tool(mc-triangulate DEPS mc_geometry mc_formats_stage mc_formats_calibration)
# The per-frame core at -O3 in the optimized builds: 5 % fewer instructions
# than -O2 (callgrind, scripts/demo's trial: 389 -> 370 M), ~3 % less CPU, the
# same bits (no FP reassociation or contraction without -ffast-math/-march).
set_source_files_properties(frame_triangulator.cc PROPERTIES
                            COMPILE_OPTIONS "$<$<CONFIG:Release,RelWithDebInfo>:-O3>")
