# libFuzzer harnesses of every parser a user's file reaches (fuzz/README.md).
#
# MC_FUZZ=ON (clang; scripts/fuzz): fuzz_NAME, linked with libFuzzer, ASan and
# UBSan, for long and smoke runs. Otherwise (the normal build, with tests):
# fuzz_replay_NAME, the same harness with replay_main.cc, run by CTest over
# corpus/NAME (seeds) and regressions/NAME (inputs of crashes found and fixed).

function(mc_add_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  if(MC_FUZZ)
    add_executable(fuzz_${name} ${name}_fuzz.cc)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${name} PRIVATE ${ARG_DEPS})
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                  ${PROJECT_BINARY_DIR}/fuzz)
  else()
    add_executable(fuzz_replay_${name} ${name}_fuzz.cc replay_main.cc)
    target_link_libraries(fuzz_replay_${name} PRIVATE ${ARG_DEPS})
    add_test(NAME fuzz_replay.${name}
             COMMAND fuzz_replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    # Leaks inside HDF5's own error paths are known (lsan.supp); ours are not.
    set_tests_properties(fuzz_replay.${name} PROPERTIES ENVIRONMENT
                         "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  endif()
endfunction()

mc_add_fuzz_target(c3d DEPS mc_formats_c3d)
mc_add_fuzz_target(trc DEPS mc_formats_trc)
mc_add_fuzz_target(bvh DEPS mc_formats_subject)
mc_add_fuzz_target(model_yaml DEPS mc_formats_subject)
mc_add_fuzz_target(marker_set DEPS mc_formats_subject)
mc_add_fuzz_target(calibration_yaml DEPS mc_formats_calibration)
mc_add_fuzz_target(wand_yaml DEPS mc_formats_calibration)
mc_add_fuzz_target(floor_yaml DEPS mc_formats_calibration)
mc_add_fuzz_target(toml_calibration DEPS mc_formats_calibration)
mc_add_fuzz_target(qualisys_calibration DEPS mc_formats_calibration)
mc_add_fuzz_target(stage_hdf5 DEPS mc_formats_stage)
mc_add_fuzz_target(lz4_chunk DEPS mc_formats_hdf5)

# The marker-set harness reads models/human20.yaml as its base model.
foreach(target fuzz_marker_set fuzz_replay_marker_set)
  if(TARGET ${target})
    target_compile_definitions(${target} PRIVATE MC_FUZZ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endforeach()
