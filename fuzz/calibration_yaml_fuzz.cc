// Camera calibration YAML files (formats/calibration): ParseCalibrationYaml.

#include "formats/calibration/calibration_file.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = mc::fuzz::Text(data, size);
  mc::fuzz::Expect([&] { mc::ParseCalibrationYaml(text, "fuzz.calibration.yaml"); });
  return 0;
}
