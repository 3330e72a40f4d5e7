// Marker-set YAML files (formats/subject/model_file.h): ParseMarkerSetYaml
// onto the repo's human20 model (its links are what the seeds name).

#include "formats/subject/model_file.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const mc::Model base = mc::ReadModelFile(MC_FUZZ_SOURCE_DIR "/models/human20.yaml");
  const std::string text = mc::fuzz::Text(data, size);
  mc::Model model = base;
  mc::fuzz::Expect([&] { mc::ParseMarkerSetYaml(text, "fuzz.markers.yaml", &model); });
  return 0;
}
