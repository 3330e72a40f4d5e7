#include "tools/mc-centroid/image_file.h"

#include <dlfcn.h>

#include <filesystem>
#include <mutex>

#include "core/util/error.h"

namespace mc {
namespace {

// The module beside the executable, else where this build put it.
ImageModuleRead* LoadModule() {
  static std::mutex mutex;
  static ImageModuleRead* read = nullptr;
  const std::lock_guard<std::mutex> lock(mutex);
  if (read != nullptr) return read;
  std::error_code error;
  const std::filesystem::path beside =
      std::filesystem::read_symlink("/proc/self/exe", error).parent_path() / kImageModuleName;
  std::string problems;
  for (const std::string& path : {beside.string(), std::string(MC_CENTROID_IMAGE_MODULE)}) {
    void* module = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (module == nullptr) {
      problems += std::string(problems.empty() ? "" : "; ") + dlerror();
      continue;
    }
    read = reinterpret_cast<ImageModuleRead*>(dlsym(module, kImageModuleSymbol));
    if (read != nullptr) return read;
    problems += "; " + path + " has no " + kImageModuleSymbol;
  }
  throw InputError(kImageModuleName, "", "the image decoder module cannot be loaded: " + problems,
                   "rebuild or reinstall mc-centroid: the module is built beside it");
}

}  // namespace

ImageFile ReadImageFile(const std::string& path) {
  ImageModuleRead* read = LoadModule();
  ImageFile image;
  std::string problem;
  const int status = read(path.c_str(), &image, &problem);
  if (status == 1) {
    throw InputError(path, "", "cannot be decoded: " + problem,
                     "the file is corrupt or truncated; replace it");
  }
  if (status != 0) {
    std::error_code error;
    if (!std::filesystem::exists(path, error)) {
      throw InputError(path, "", "does not exist", "check the image sequence");
    }
    throw InputError(path, "", "cannot be decoded as a PGM, PNG or TIFF image",
                     "the file is corrupt or truncated; replace it");
  }
  return image;
}

}  // namespace mc
