// TRC files (formats/trc): ParseTrc.

#include "formats/trc/trc.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = mc::fuzz::Text(data, size);
  mc::fuzz::Expect([&] { mc::ParseTrc(text, "fuzz.trc"); });
  return 0;
}
