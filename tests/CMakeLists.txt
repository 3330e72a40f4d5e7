# Test support: where the shared real data and the built tools are.
add_library(mc_test_support STATIC support/test_support.cc)
target_include_directories(mc_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mc_test_support PUBLIC mc_util GTest::gtest)
target_compile_definitions(mc_test_support PRIVATE
  MC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MC_BIN_DIR="${PROJECT_BINARY_DIR}/bin")

# The malloc-counting harness of the allocation tests; only they link it (its
# malloc replaces the C library's for the whole executable).
add_library(mc_test_allocation_counter STATIC support/allocation_counter.cc)
target_include_directories(mc_test_allocation_counter PUBLIC ${PROJECT_SOURCE_DIR})

# Test directories mirror the source tree.
foreach(dir core/util core/geometry core/kinematics models
            formats/yaml formats/hdf5 formats/stage formats/subject formats/calibration formats/c3d formats/trc
            formats/opensim)
  add_subdirectory(${dir})
endforeach()
mc_add_subdirectories(tools)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/CMakeLists.txt)
  add_subdirectory(e2e)
endif()
