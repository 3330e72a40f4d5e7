#pragma once

// HDF5 filter plugins and the statically linked tools.
//
// Executables marked MC_STATIC_HDF5 (CMakeLists.txt: mc-triangulate,
// mc-label, mc-solve, mc-export) carry their own copy of libhdf5. A filter
// plugin (hdf5-filter-plugin's libh5lz4.so, anything on HDF5_PLUGIN_PATH)
// links the shared libhdf5.so, so loading one would put a second copy of the
// library into the process, with its own ids, free lists and error stacks:
// the plugin's calls would act on the wrong copy. In such a process plugin
// loading is turned off before this layer's first HDF5 call, and a dataset
// that needs a filter HDF5 does not have here is an error saying which filter
// and what to do (RequireFilters), never a crash or one error per read.

#include <hdf5.h>

#include <string>

namespace mc::h5 {

// True when libhdf5 lies in the same loaded object as this code (linked in
// statically), false when it is a shared library of its own.
bool Hdf5LinkedStatically();

// Once per process, thread-safe: in a statically linked process, turns HDF5's
// plugin loading off (H5PLset_loading_state(0)). Every entry point of this
// layer calls it (through SilenceErrorPrinting), before any HDF5 call that
// could look for a plugin.
void PrepareLibrary();

// False when this process never loads filter plugins (see above).
bool PluginLoadingEnabled();

// Throws InputError(file, path, ...) naming the first filter of `dataset`
// that HDF5 cannot apply here (its id and name, why, what to do); returns
// when every filter is available.
void RequireFilters(hid_t dataset, const std::string& file, const std::string& path);

}  // namespace mc::h5
