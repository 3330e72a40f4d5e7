// Qualisys .qca.txt calibration exports (formats/calibration/qualisys_calibration.h).

#include "formats/calibration/qualisys_calibration.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = mc::fuzz::Text(data, size);
  mc::fuzz::Expect([&] { mc::ParseQualisysCalibration(text, "fuzz.qca.txt"); });
  mc::QualisysImportOptions raw;
  raw.raw_distortion = true;
  mc::fuzz::Expect([&] { mc::ParseQualisysCalibration(text, "fuzz.qca.txt", raw); });
  return 0;
}
