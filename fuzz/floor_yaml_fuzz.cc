// Floor frame YAML files (formats/calibration/floor_file.h): ParseFloorYaml.

#include "formats/calibration/floor_file.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = mc::fuzz::Text(data, size);
  mc::fuzz::Expect([&] { mc::ParseFloorYaml(text, "fuzz.floor.yaml"); });
  return 0;
}
