// Calibration wand YAML files (formats/calibration/wand_file.h): ParseWandYaml.

#include "formats/calibration/wand_file.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = mc::fuzz::Text(data, size);
  mc::fuzz::Expect([&] { mc::ParseWandYaml(text, "fuzz.wand.yaml"); });
  return 0;
}
