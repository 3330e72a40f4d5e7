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
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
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
find_package(HDF5 REQUIRED COMPONENTS C HL)
# mc_hdf5: HDF5 for the project's libraries. An executable whose target
# property MC_STATIC_HDF5 is ON links Debian's libhdf5.a instead of the shared
# library: the shared one pulls in ~35 more libraries (curl, gnutls, krb5,
# ldap, ...), and loading them cost ~11 ms CPU of every process, a third of
# mc-export's whole run (README, Performance). Only executables that never
# need HDF5 filter plugins get it (a plugin links the shared library: two
# copies of HDF5 in one process), and formats/hdf5/plugins.h turns plugin
# loading off in them.
option(MC_STATIC_HDF5 "Link libhdf5.a into the executables marked MC_STATIC_HDF5" ON)
find_package(CLI11 CONFIG REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
get_filename_component(mc_hdf5_dir "${HDF5_C_LIBRARY_hdf5}" DIRECTORY)
find_file(MC_HDF5_STATIC_LIBRARY libhdf5.a PATHS "${mc_hdf5_dir}" NO_DEFAULT_PATH)
# The small C libraries under HDF5, the chunk codecs and yaml-cpp likewise:
# static archives for the same executables (each shared library costs its
# loading and relocation at every start: mc-export --version 6.2 -> 3.6 ms
# CPU with all of them static).
set(mc_static_archives ON)
foreach(archive sz aec z lz4 deflate yaml-cpp)
  find_library(MC_STATIC_LIB_${archive} lib${archive}.a)
  if(NOT MC_STATIC_LIB_${archive})
    set(mc_static_archives OFF)
  endif()
endforeach()
if(NOT (MC_STATIC_HDF5 AND MC_HDF5_STATIC_LIBRARY AND mc_static_archives))
  set(MC_STATIC_HDF5 OFF)
endif()
set(mc_static "$<BOOL:$<TARGET_PROPERTY:MC_STATIC_HDF5>>")
# mc_static_choice(NAME SHARED ARCHIVE...): an interface library that links
# SHARED, or the archives into executables marked MC_STATIC_HDF5.
function(mc_static_choice name shared)
  add_library(${name} INTERFACE)
  if(MC_STATIC_HDF5)
    string(REPLACE ";" "$<SEMICOLON>" archives "${ARGN}")
    target_link_libraries(${name} INTERFACE "$<IF:${mc_static},${archives},${shared}>")
    # The headers of the shared form serve the archives too.
    if(TARGET ${shared})
      target_include_directories(${name} INTERFACE
                                 $<TARGET_PROPERTY:${shared},INTERFACE_INCLUDE_DIRECTORIES>)
    endif()
  else()
    target_link_libraries(${name} INTERFACE ${shared})
  endif()
endfunction()
mc_static_choice(mc_zlib ZLIB::ZLIB ${MC_STATIC_LIB_z})
mc_static_choice(mc_lz4 PkgConfig::LZ4 ${MC_STATIC_LIB_lz4})
mc_static_choice(mc_libdeflate PkgConfig::LIBDEFLATE ${MC_STATIC_LIB_deflate})
mc_static_choice(mc_yaml_cpp yaml-cpp ${MC_STATIC_LIB_yaml-cpp})
add_library(mc_hdf5 INTERFACE)
if(MC_STATIC_HDF5)
  target_include_directories(mc_hdf5 INTERFACE ${HDF5_INCLUDE_DIRS})
  target_compile_definitions(mc_hdf5 INTERFACE ${HDF5_DEFINITIONS})
  target_link_libraries(mc_hdf5 INTERFACE
    "$<${mc_static}:${MC_HDF5_STATIC_LIBRARY};${MC_STATIC_LIB_sz};${MC_STATIC_LIB_aec};mc_zlib;${CMAKE_DL_LIBS};m>"
    "$<$<NOT:${mc_static}>:HDF5::HDF5>")
else()
  target_link_libraries(mc_hdf5 INTERFACE HDF5::HDF5)
endif()
if(MC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()
if(MC_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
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
# per-process start-up is most of their time (mc_hdf5 above).
foreach(tool mc-triangulate mc-label mc-solve mc-export)
  if(TARGET ${tool})
    set_property(TARGET ${tool} PROPERTY MC_STATIC_HDF5 ON)
  endif()
endforeach()
# Those of them without a shared C++ library left (mc-label and mc-solve load
# glog through Ceres, which needs libstdc++.so: one copy of the C++ runtime
# per process) take libstdc++ and libgcc statically too.
if(MC_STATIC_HDF5)
  foreach(tool mc-triangulate mc-export)
    if(TARGET ${tool})
      target_link_options(${tool} PRIVATE -static-libstdc++ -static-libgcc)
    endif()
  endforeach()
endif()
if(MC_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(fuzz)  # the harnesses as replay tests of their corpus
endif()
if(MC_BUILD_BENCH AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
