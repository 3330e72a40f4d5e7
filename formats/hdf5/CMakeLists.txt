# LZ4 and deflate chunks are also encoded and decoded in-process (lz4_chunk.h,
# chunk_compression.h): libdeflate inflates HDF5's zlib streams several times
# faster than zlib, outside HDF5's lock.
# (liblz4 and libdeflate are found in the top-level CMakeLists.txt: static
# archives for the MC_STATIC_HDF5 executables.)
mc_add_library(mc_formats_hdf5 DEPS mc_util mc_hdf5 mc_zlib ${CMAKE_DL_LIBS} mc_lz4 mc_libdeflate)
