// TOML camera calibrations (formats/calibration/toml_calibration.h).

#include "formats/calibration/toml_calibration.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = mc::fuzz::Text(data, size);
  mc::fuzz::Expect([&] { mc::ParseTomlCalibration(text, "fuzz.toml"); });
  return 0;
}
