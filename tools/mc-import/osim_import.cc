#include "tools/mc-import/osim_import.h"

#include "core/util/error.h"
#include "formats/opensim/osim_model.h"
#include "formats/subject/model_file.h"

namespace mc {

void ImportOsim(const ImportOptions& options, ImportSummary* summary) {
  if (options.as_points) throw UsageError("--as-points takes a C3D or TRC file, not a model");
  const Model model = ReadOsimModel(options.input_path);
  WriteModelFile(options.output_path, model);
  summary->output_kind = "model";
  summary->num_coordinates = model.num_dof();
  summary->num_markers = model.num_markers();
}

}  // namespace mc
