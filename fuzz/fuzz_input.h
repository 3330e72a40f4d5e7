#pragma once

// What every fuzz harness shares (fuzz/README.md): the input as text or
// bytes, and the one exception a parser may end with. A reader given any
// bytes must return or throw InputError (the file, the place, the problem);
// anything else that escapes (another exception, a crash, a sanitizer report,
// a hang) is a bug the fuzzer reports.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/util/error.h"

namespace mc::fuzz {

inline std::string Text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

inline std::vector<uint8_t> Bytes(const uint8_t* data, size_t size) {
  return std::vector<uint8_t>(data, data + size);
}

// Runs `parse`; an InputError is the expected answer to a bad file.
template <typename Parse>
void Expect(Parse parse) {
  try {
    parse();
  } catch (const InputError&) {
  }
}

}  // namespace mc::fuzz
