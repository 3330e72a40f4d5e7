find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
mc_add_tool(mc-centroid DEPS mc_formats_stage mc_formats_calibration mc_util Eigen3::Eigen
            yaml-cpp ${OpenCV_LIBS})
target_include_directories(mc_centroid_lib SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
