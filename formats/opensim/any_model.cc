#include "formats/opensim/any_model.h"

#include "formats/opensim/osim_model.h"
#include "formats/subject/model_file.h"

namespace mc {

Model ReadAnyModelFile(const std::string& path) {
  return IsOsimPath(path) ? ReadOsimModel(path) : ReadModelFile(path);
}

}  // namespace mc
