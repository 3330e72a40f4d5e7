find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
mc_add_tool(mc-centroid DEPS mc_formats_stage mc_formats_calibration mc_util Eigen3::Eigen
            yaml-cpp ${CMAKE_DL_LIBS})
# OpenCV's image decoders in a module mc-centroid loads only when it reads an
# image file (image_file.h): linked in, their ~140 shared libraries were
# loaded at every start (~120-180 ms CPU).
add_library(mc_centroid_imgcodecs MODULE imgcodecs/module.cc)
target_include_directories(mc_centroid_imgcodecs PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(mc_centroid_imgcodecs SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mc_centroid_imgcodecs PRIVATE ${OpenCV_LIBS})
set_target_properties(mc_centroid_imgcodecs PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY
                                                               ${PROJECT_BINARY_DIR}/bin)
# Found beside the executable, else here (tests and benches run from elsewhere).
target_compile_definitions(
  mc_centroid_lib PRIVATE MC_CENTROID_IMAGE_MODULE="$<TARGET_FILE:mc_centroid_imgcodecs>")
add_dependencies(mc_centroid_lib mc_centroid_imgcodecs)
