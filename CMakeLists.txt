cmake_minimum_required(VERSION 3.25)
project(mocap VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(MC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MC_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(MC_BUILD_BENCH "Build the benchmarks" ON)
# scripts/fuzz: clang + libFuzzer; builds only the parser libraries and fuzz/.
option(MC_FUZZ "Build the libFuzzer harnesses of fuzz/ (clang) instead of the tools" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(MC_SANITIZE)
  # -O1 as the sanitizers' documentation advises: at -O0 Eigen's unoptimized
  # expression templates made the sanitized tests 7-11x slower (20 of CI's 55
  # minutes) for ~40 % less compile time.
  add_compile_options(-O1 -fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MC_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
# HDF5, the codecs, yaml-cpp and Ceres, with the choice of their static archives
# for the short-lived stages (mc_hdf5, mc_zlib, mc_lz4, mc_libdeflate,
# mc_yaml_cpp, Ceres::ceres): cmake/MocapDependencies.cmake.
include(MocapDependencies)
if(MC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()
if(MC_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

include(MocapHelpers)

configure_file(core/util/version.h.in ${PROJECT_BINARY_DIR}/generated/mocap/version.h)

# Layers only point down: util -> geometry -> kinematics -> formats -> pipeline -> tools.
add_subdirectory(core/util)
add_subdirectory(core/geometry)
add_subdirectory(core/kinematics)
add_subdirectory(formats)
if(MC_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
add_subdirectory(pipeline)
mc_add_subdirectories(tools)
# The stages after the centroids run once per trial on small files: their
# per-process start-up is most of their time (cmake/MocapDependencies.cmake). mc-centroid too
# (issue 22): the shared libhdf5's ~35 libraries were 14 ms CPU of its start
# (--version 19.6 -> 5.9 ms), 3 % of frames -> BVH. It decodes the frames
# files' own codecs (none, deflate, LZ4) itself; a file that needs any other
# filter plugin is refused with the h5repack fix. Its OpenCV module (image
# sequences, mask images) links the shared libhdf5 but never calls it. It
# keeps the shared libstdc++, which that module shares.
mc_link_statically(mc-triangulate mc-label mc-solve mc-export mc-centroid)
# With no shared C++ library left (Ceres' glog is an archive too) they take
# libstdc++ and libgcc statically as well.
mc_link_cxx_runtime_statically(mc-triangulate mc-label mc-solve mc-export)
if(MC_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(fuzz)  # the harnesses as replay tests of their corpus
endif()
if(MC_BUILD_BENCH AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
