find_package(Ceres REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d aruco)
mc_add_tool(mc-calibrate DEPS mc_pipeline_subject mc_kinematics mc_geometry mc_formats_stage mc_formats_subject
            mc_formats_calibration mc_formats_yaml Ceres::ceres ${OpenCV_LIBS})
