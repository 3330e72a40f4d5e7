# Benchmarks (Google Benchmark): one executable per benchmark file, in bin/.
# Build one with `cmake --build build --target <name>` and run build/bin/<name>.

# mc-centroid: the blob detector against an OpenCV baseline on the same frames,
# and end to end from a frames file.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
add_executable(centroid_bench centroid_bench.cc)
target_link_libraries(centroid_bench PRIVATE mc_centroid_lib mc_synth_lib mc_formats_stage
                                             benchmark::benchmark ${OpenCV_LIBS})
set_target_properties(centroid_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# mc-triangulate: epipolar pair search against brute force, 20 to 320 markers.
add_executable(triangulate_bench triangulate_bench.cc)
target_link_libraries(triangulate_bench PRIVATE mc_triangulate_lib mc_synth_lib benchmark::benchmark)
target_compile_definitions(triangulate_bench PRIVATE MC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
set_target_properties(triangulate_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# mc-solve: warm-started marker IK per frame, human20-115 with 20 and 40 markers.
add_executable(solve_bench solve_bench.cc)
target_link_libraries(solve_bench PRIVATE mc_synth_lib mc_kinematics mc_formats_subject benchmark::benchmark)
target_compile_definitions(solve_bench PRIVATE MC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
set_target_properties(solve_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
