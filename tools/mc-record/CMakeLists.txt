find_package(PkgConfig REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
# LZ4 chunks are encoded here, in the HDF5 LZ4 filter's layout (chunk_encoding.h).
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
mc_add_tool(mc-record DEPS mc_formats_stage mc_formats_calibration mc_formats_yaml mc_util
            PkgConfig::ARAVIS PkgConfig::LZ4 Threads::Threads)
