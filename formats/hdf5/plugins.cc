#include "formats/hdf5/plugins.h"

#include <dlfcn.h>

#include "core/util/error.h"
#include "formats/hdf5/lz4_chunk.h"

namespace mc::h5 {
namespace {

// The base address of the loaded object (executable or shared library) that
// holds `address`; nullptr when unknown.
const void* ObjectBase(const void* address) {
  Dl_info info{};
  if (dladdr(address, &info) == 0) return nullptr;
  return info.dli_fbase;
}

}  // namespace

bool Hdf5LinkedStatically() {
  // Position-independent code takes H5open's address from the GOT: where the
  // function really is, not a stub in the caller.
  const void* library = ObjectBase(reinterpret_cast<const void*>(&H5open));
  const void* here = ObjectBase(reinterpret_cast<const void*>(&Hdf5LinkedStatically));
  return library != nullptr && library == here;
}

void PrepareLibrary() {
  static const bool prepared = [] {
    if (Hdf5LinkedStatically()) H5PLset_loading_state(0);
    return true;
  }();
  (void)prepared;
}

bool PluginLoadingEnabled() {
  PrepareLibrary();
  unsigned state = 0;
  return H5PLget_loading_state(&state) >= 0 && state != 0;
}

void RequireFilters(hid_t dataset, const std::string& file, const std::string& path) {
  PrepareLibrary();
  const hid_t create = H5Dget_create_plist(dataset);
  if (create < 0) return;
  const int count = H5Pget_nfilters(create);
  for (int i = 0; i < count; ++i) {
    unsigned flags = 0, config = 0;
    size_t values = 0;
    char stored_name[128] = {0};
    const H5Z_filter_t id = H5Pget_filter2(create, static_cast<unsigned>(i), &flags, &values,
                                           nullptr, sizeof(stored_name), stored_name, &config);
    // With plugin loading off, H5Zfilter_avail looks only at the filters
    // built in or registered.
    if (id < 0 || H5Zfilter_avail(id) > 0) continue;
    H5Pclose(create);
    // The plugin's own name for LZ4 is a sentence with a URL.
    const std::string name = id == kLz4FilterId       ? std::string("lz4")
                             : stored_name[0] != '\0' ? std::string(stored_name)
                                                      : std::string("unnamed");
    const std::string filter = "HDF5 filter " + std::to_string(id) + " ('" + name + "')";
    if (!PluginLoadingEnabled()) {
      throw InputError(
          file, path,
          "is compressed with " + filter +
              ", which this tool cannot apply: it carries its own copy of HDF5 (linked "
              "statically) and loads no filter plugins, since a plugin would bring in a second "
              "copy of the library",
          "rewrite the file with the filters built into HDF5, e.g. 'h5repack -f SHUF -f GZIP=4 " +
              file + " OUT.h5', and give OUT.h5");
    }
    if (id == kLz4FilterId) {
      throw InputError(file, path, "is compressed with " + filter + ", which HDF5 cannot load here",
                       "install the Debian package hdf5-filter-plugin (libh5lz4.so), or point "
                       "HDF5_PLUGIN_PATH at the directory holding it");
    }
    throw InputError(file, path, "is compressed with " + filter + ", which HDF5 cannot load here",
                     "install that filter's plugin, or point HDF5_PLUGIN_PATH at it");
  }
  H5Pclose(create);
}

}  // namespace mc::h5
