find_package(PkgConfig REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
mc_add_tool(mc-record DEPS mc_formats_stage mc_formats_calibration mc_formats_yaml mc_util
            PkgConfig::ARAVIS Threads::Threads)
