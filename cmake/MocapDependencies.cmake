# The project's third-party libraries, and which executables link them from
# Debian's static archives. Included once from the top-level CMakeLists, so
# that every directory sees these targets.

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
# Ceres: Debian's Ceres::ceres is already libceres.a, but its dependencies
# come as shared libraries (glog, gflags, SuiteSparse, CXSparse, ATLAS's
# LAPACK/BLAS, and under them unwind, lzma, gfortran, quadmath, TBB): 24
# libraries loaded by every mc-label and mc-solve run, ~7 ms CPU of each
# (LD_DEBUG=statistics, README "Performance"). Executables marked
# MC_STATIC_HDF5 take Debian's archives of them instead; METIS (no archive
# in Debian 12), libunwind (below) and libgomp stay shared. Ceres is found here, at the
# top, so that every directory sees this one Ceres::ceres.
find_package(Ceres REQUIRED)
set(mc_ceres_archive_names glog gflags gcc_eh spqr cholmod ccolamd camd colamd amd
                           suitesparseconfig cxsparse f77blas cblas atlas)
# libgcc_eh first: libunwind (shared: its archive is not position-independent;
# glog's stack traces use it) defines _Unwind_Resume & co. too, and C++
# exceptions must take libgcc's.
execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libgcc_eh.a
                OUTPUT_VARIABLE MC_STATIC_LIB_gcc_eh OUTPUT_STRIP_TRAILING_WHITESPACE)
set(mc_ceres_archives)
foreach(archive ${mc_ceres_archive_names})
  if(NOT archive STREQUAL "gcc_eh")
    find_library(MC_STATIC_LIB_${archive} lib${archive}.a)
  endif()
  list(APPEND mc_ceres_archives ${MC_STATIC_LIB_${archive}})
  if(NOT MC_STATIC_LIB_${archive})
    set(mc_ceres_static OFF)
  endif()
endforeach()
# ATLAS's LAPACK (the alternative Debian's liblapack.so points to here: the same code), and
# the Fortran runtime it needs.
find_library(MC_STATIC_LIB_lapack_atlas liblapack.a PATHS /usr/lib/x86_64-linux-gnu/atlas
             NO_DEFAULT_PATH)
execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libgfortran.a
                OUTPUT_VARIABLE MC_STATIC_LIB_gfortran OUTPUT_STRIP_TRAILING_WHITESPACE)
execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libquadmath.a
                OUTPUT_VARIABLE MC_STATIC_LIB_quadmath OUTPUT_STRIP_TRAILING_WHITESPACE)
find_library(MC_SHARED_LIB_metis NAMES metis libmetis.so.5)
find_library(MC_SHARED_LIB_unwind NAMES unwind)
foreach(lib MC_STATIC_LIB_lapack_atlas MC_STATIC_LIB_gfortran MC_STATIC_LIB_quadmath
            MC_SHARED_LIB_metis MC_SHARED_LIB_unwind)
  if(NOT ${lib} OR NOT IS_ABSOLUTE "${${lib}}" OR NOT EXISTS "${${lib}}")
    set(mc_ceres_static OFF)
  endif()
endforeach()
if(NOT DEFINED mc_ceres_static AND MC_STATIC_HDF5)
  get_target_property(mc_ceres_shared_deps Ceres::ceres INTERFACE_LINK_LIBRARIES)
  set(mc_ceres_deps)
  foreach(dep ${mc_ceres_shared_deps})
    list(APPEND mc_ceres_deps "$<$<NOT:${mc_static}>:${dep}>")
  endforeach()
  # One group, rescanned: the archives refer to each other in cycles.
  string(REPLACE ";" "," mc_ceres_group
                 "${mc_ceres_archives};${MC_STATIC_LIB_lapack_atlas};${MC_STATIC_LIB_gfortran};${MC_STATIC_LIB_quadmath}")
  list(APPEND mc_ceres_deps
       "$<${mc_static}:$<LINK_GROUP:RESCAN,${mc_ceres_group}>>"
       "$<${mc_static}:${MC_SHARED_LIB_metis}>" "$<${mc_static}:${MC_SHARED_LIB_unwind}>"
       "$<${mc_static}:gomp>"
       "$<${mc_static}:Threads::Threads>" "$<${mc_static}:Eigen3::Eigen>")
  set_target_properties(Ceres::ceres PROPERTIES INTERFACE_LINK_LIBRARIES "${mc_ceres_deps}")
endif()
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

# mc_link_statically(TOOL...): the tools that run once per trial on small
# files, whose per-process start-up is most of their time, take the archives
# above (MC_STATIC_HDF5).
function(mc_link_statically)
  foreach(tool ${ARGN})
    if(TARGET ${tool})
      set_property(TARGET ${tool} PROPERTY MC_STATIC_HDF5 ON)
    endif()
  endforeach()
endfunction()

# mc_link_cxx_runtime_statically(TOOL...): libstdc++ and libgcc static too,
# for tools that load no other shared C++ library.
function(mc_link_cxx_runtime_statically)
  if(MC_STATIC_HDF5)
    foreach(tool ${ARGN})
      if(TARGET ${tool})
        target_link_options(${tool} PRIVATE -static-libstdc++ -static-libgcc)
      endif()
    endforeach()
  endif()
endfunction()
