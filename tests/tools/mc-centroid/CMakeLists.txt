# OpenCV writes the tests' image files (mc-centroid itself loads its decoders
# as a module, image_file.h).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
mc_add_test(centroid DEPS mc_centroid_lib mc_synth_lib mc_eval_lib mc_formats_stage
            mc_formats_hdf5 ${OpenCV_LIBS})
foreach(test centroid_mask_threshold_test centroid_tool_test)
  if(TARGET ${test})
    target_include_directories(${test} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  endif()
endforeach()
