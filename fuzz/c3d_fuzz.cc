// C3D files (formats/c3d): ParseC3d, strict and with allow_truncated.

#include "formats/c3d/c3d.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<uint8_t> bytes = mc::fuzz::Bytes(data, size);
  mc::fuzz::Expect([&] { mc::ParseC3d(bytes, "fuzz.c3d"); });
  mc::C3dReadOptions options;
  options.allow_truncated = true;
  options.zero_is_missing = false;
  mc::fuzz::Expect([&] { mc::ParseC3d(bytes, "fuzz.c3d", options); });
  return 0;
}
