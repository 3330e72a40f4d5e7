mc_add_test(triangulate DEPS mc_triangulate_lib mc_eval_lib)
# The end-to-end tests run the virtual studio and the tool itself.
foreach(test triangulate_accuracy_test triangulate_tool_test triangulate_real_motion_test)
  if(TARGET ${test})
    add_dependencies(${test} mc-synth mc-triangulate mc-eval)
  endif()
endforeach()
target_link_libraries(triangulate_allocation_test PRIVATE mc_test_allocation_counter)
