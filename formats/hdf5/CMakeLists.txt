# LZ4 and deflate chunks are also encoded and decoded in-process (lz4_chunk.h,
# chunk_compression.h): libdeflate inflates HDF5's zlib streams several times
# faster than zlib, outside HDF5's lock.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
mc_add_library(mc_formats_hdf5 DEPS mc_util mc_hdf5 ZLIB::ZLIB ${CMAKE_DL_LIBS} PkgConfig::LZ4
               PkgConfig::LIBDEFLATE)
