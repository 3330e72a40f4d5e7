# One helper for every library, tool and test target of the project.
#
# Sources are globbed per directory (CONFIGURE_DEPENDS): each directory is one
# concern, so "every .cc here belongs to this target" is the rule, and adding a
# file needs no edit of a shared CMakeLists.

# mc_add_library(NAME DEPS dep...): a static library of all *.cc in the
# current directory except main.cc and *_test.cc. Headers are included as
# "core/util/error.h", "formats/hdf5.h", "tools/mc-synth/render.h".
function(mc_add_library name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  list(FILTER srcs EXCLUDE REGEX "(/main\\.cc|_test\\.cc)$")
  if(srcs)
    add_library(${name} STATIC ${srcs})
    set(scope PUBLIC)
  else()  # a header-only layer
    add_library(${name} INTERFACE)
    set(scope INTERFACE)
  endif()
  target_include_directories(${name} ${scope} ${PROJECT_SOURCE_DIR}
                                              ${PROJECT_BINARY_DIR}/generated)
  target_link_libraries(${name} ${scope} ${ARG_DEPS})
endfunction()

# mc_add_tool(NAME DEPS dep...): the executable NAME from main.cc, plus (when
# the directory has other sources) the library NAME_lib holding the stage's
# algorithm, so that tests can run it in-process.
function(mc_add_tool name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  list(FILTER srcs EXCLUDE REGEX "(/main\\.cc|_test\\.cc)$")
  string(REPLACE "-" "_" lib ${name})
  set(lib ${lib}_lib)
  if(srcs)
    add_library(${lib} STATIC ${srcs})
    set(scope PUBLIC)
  else()
    add_library(${lib} INTERFACE)
    set(scope INTERFACE)
  endif()
  target_include_directories(${lib} ${scope} ${PROJECT_SOURCE_DIR}
                                             ${PROJECT_BINARY_DIR}/generated)
  target_link_libraries(${lib} ${scope} ${ARG_DEPS})
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
  target_link_libraries(${name} PRIVATE ${lib} mc_util CLI11::CLI11)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

# mc_add_test(PREFIX DEPS dep...): one GoogleTest binary per *_test.cc in the
# current directory (PREFIX_<file>), so that a test file that does not build
# never blocks its neighbours; each test is registered with CTest.
# TEST_PROPERTIES: CTest properties for every test of the directory, e.g.
# RUN_SERIAL TRUE for tests timed by real devices that a loaded machine upsets.
function(mc_add_test prefix)
  cmake_parse_arguments(ARG "" "" "DEPS;TEST_PROPERTIES" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
  foreach(src ${srcs})
    get_filename_component(stem ${src} NAME_WE)
    set(name ${prefix}_${stem})
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${ARG_DEPS} mc_test_support GTest::gtest_main)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                         PROPERTIES ENVIRONMENT "MC_BIN_DIR=${PROJECT_BINARY_DIR}/bin"
                                    ${ARG_TEST_PROPERTIES})
  endforeach()
endfunction()

# Adds every subdirectory of DIR that has a CMakeLists.txt.
function(mc_add_subdirectories dir)
  file(GLOB children RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/${dir}
       ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*)
  list(SORT children)
  foreach(child ${children})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${child}/CMakeLists.txt)
      add_subdirectory(${dir}/${child})
    endif()
  endforeach()
endfunction()
