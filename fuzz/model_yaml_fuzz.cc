// Subject model YAML files (formats/subject/model_file.h): ParseModelYaml.

#include "formats/subject/model_file.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = mc::fuzz::Text(data, size);
  mc::fuzz::Expect([&] { mc::ParseModelYaml(text, "fuzz.yaml"); });
  return 0;
}
