#include "formats/stage/stage_provenance.h"

#include "mocap/version.h"

namespace mc {

Provenance StageProvenance(const std::string& creator, const std::string& command_line,
                           const std::vector<std::string>& inputs,
                           const std::vector<std::string>& stage_inputs) {
  Provenance provenance;
  provenance.creator = creator;
  provenance.creator_version = kVersion;
  provenance.command_line = command_line;
  for (const std::string& path : inputs) {
    if (!path.empty()) provenance.inputs.push_back(path);
  }
  for (const std::string& path : stage_inputs) CarryHistory(ReadProvenance(path), &provenance);
  return provenance;
}

}  // namespace mc
