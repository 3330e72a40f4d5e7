# mc-solve against Simbody's Assembler (Markers goal), the engine under
# OpenSim's inverse kinematics: built only when Simbody is found
# (Debian: libsimbody-dev).
find_package(Simbody QUIET)
if(NOT Simbody_FOUND)
  message(STATUS "Simbody not found: bench/simbody (simbody_bench) is not built")
  return()
endif()
foreach(dep mc_synth_lib mc_kinematics mc_formats_subject)
  if(NOT TARGET ${dep})
    return()
  endif()
endforeach()

add_executable(simbody_bench simbody_bench.cc model_to_simbody.cc)
target_include_directories(simbody_bench PRIVATE ${Simbody_INCLUDE_DIR})
target_link_libraries(simbody_bench PRIVATE mc_synth_lib mc_kinematics mc_formats_subject
                                            ${Simbody_LIBRARIES} benchmark::benchmark)
target_compile_definitions(simbody_bench PRIVATE MC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
# Debian's Simbody is built without NDEBUG and its class layouts depend on it
# (with NDEBUG it crashes in realizeTopology): undo the -DNDEBUG that Release
# and RelWithDebInfo add, for these files only (-U comes after the -D).
target_compile_options(simbody_bench PRIVATE -UNDEBUG)
# Simbody 3.7's index types meet C++20's rewritten comparisons as ambiguous
# overloads: these two files are C++17 (the headers they use from the
# project are too).
set_target_properties(simbody_bench PROPERTIES CXX_STANDARD 17)
set_target_properties(simbody_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# On OpenSim's own example (../shared/data/opensim-gait2354): opensim_ik_bench.cc.
if(TARGET mc_formats_opensim AND TARGET mc_formats_trc)
  add_executable(opensim_ik_bench opensim_ik_bench.cc model_to_simbody.cc)
  target_include_directories(opensim_ik_bench PRIVATE ${Simbody_INCLUDE_DIR})
  target_link_libraries(opensim_ik_bench PRIVATE mc_kinematics mc_formats_opensim mc_formats_trc
                                                 ${Simbody_LIBRARIES})
  target_compile_definitions(opensim_ik_bench PRIVATE MC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(opensim_ik_bench PRIVATE -UNDEBUG)
  set_target_properties(opensim_ik_bench PROPERTIES CXX_STANDARD 17 RUNTIME_OUTPUT_DIRECTORY
                                                    ${PROJECT_BINARY_DIR}/bin)
endif()
