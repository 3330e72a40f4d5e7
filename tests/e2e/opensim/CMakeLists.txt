# The OpenSim paths of mc-import, mc-solve and mc-export on small hand-written
# files (opensim_cli_test), and OpenSim's gait2354 example (../shared/data/opensim-gait2354) through
# mc-import, mc-solve --model *.osim --ik-setup and mc-export .mot, against
# OpenSim's own IK result. Skips without the shared data.
mc_add_test(opensim_e2e DEPS mc_formats_opensim mc_formats_stage mc_formats_trc)
foreach(tool mc-import mc-solve mc-export)
  if(TARGET ${tool})
    add_dependencies(opensim_e2e_opensim_ik_test ${tool})
    add_dependencies(opensim_e2e_opensim_cli_test ${tool})
  endif()
endforeach()
