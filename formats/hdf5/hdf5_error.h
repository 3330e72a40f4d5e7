#pragma once

#include <string>

namespace mc::h5 {

// HDF5 prints its error stack to stderr by default. The library here is built
// thread-safe, where that setting and the error stack are per thread, so every
// entry point of this layer calls SilenceErrorPrinting() for its thread; its
// first call in the process also runs PrepareLibrary() (plugins.h).
void SilenceErrorPrinting();

// The calling thread's HDF5 error stack as one line: what the outermost call
// attempted and the innermost cause ("unable to create dataset: name already
// exists"); clears the stack.
// Empty when the stack is empty.
std::string TakeErrorStack();

// Throws mc::InputError(file, place, problem + " (HDF5: " + the error stack + ")", remedy).
[[noreturn]] void ThrowWithStack(const std::string& file, const std::string& place,
                                 const std::string& problem, const std::string& remedy = "");

// The same with a stack the caller took earlier (TakeErrorStack), for callers
// that must make other HDF5 calls, which clear the stack, before throwing.
[[noreturn]] void ThrowWithTakenStack(const std::string& file, const std::string& place,
                                      const std::string& problem, const std::string& stack,
                                      const std::string& remedy = "");

}  // namespace mc::h5
