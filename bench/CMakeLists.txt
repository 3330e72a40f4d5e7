# Benchmarks (Google Benchmark): one executable per benchmark file, in bin/.
# Build one with `cmake --build build --target <name>` and run build/bin/<name>.

# mc_add_bench(NAME DEPS dep...): NAME from NAME.cc; skipped while the file or
# a library it measures is not in the tree yet.
function(mc_add_bench name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cc)
    return()
  endif()
  foreach(dep ${ARG_DEPS})
    if(dep MATCHES "^mc_" AND NOT TARGET ${dep})
      return()
    endif()
  endforeach()
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE MC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

# mc-centroid: the blob detector against an OpenCV baseline on the same frames,
# and end to end from a frames file.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
mc_add_bench(centroid_bench DEPS mc_centroid_lib mc_synth_lib mc_formats_stage ${OpenCV_LIBS})
target_include_directories(centroid_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# mc-triangulate: epipolar pair search against brute force, 20 to 320 markers.
mc_add_bench(triangulate_bench DEPS mc_triangulate_lib mc_synth_lib)

# mc-solve: warm-started marker IK per frame, human20-115 with 20 and 40 markers.
mc_add_bench(solve_bench DEPS mc_synth_lib mc_kinematics mc_formats_subject)

# mc-label: the tracking loop, 20 to 160 markers; local swaps against an exact
# assignment in the same run.
mc_add_bench(label_bench DEPS mc_label_lib mc_synth_lib mc_kinematics mc_formats_subject)

# Benchmarks with dependencies of their own: mc-solve against Simbody's
# Assembler (simbody/), mc-record from fake GigE cameras (record/).
foreach(dir simbody record report)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
