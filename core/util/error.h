#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace mc {

// Bad input or failed I/O: the message names the file, the place in it, what is
// wrong and what to do. `main` catches it, prints it on stderr and exits 1.
//
//   throw InputError(path, "line 12", "unknown parent link 'torso'",
//                    "define the link before it is used as a parent");
//   -> "model.yaml: line 12: unknown parent link 'torso'. Fix: define ..."
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string place, std::string problem, std::string remedy = "");

  const std::string& file() const { return file_; }
  const std::string& place() const { return place_; }
  const std::string& problem() const { return problem_; }
  const std::string& remedy() const { return remedy_; }

 private:
  std::string file_;
  std::string place_;
  std::string problem_;
  std::string remedy_;
};

// A wrong command line: `main` prints it and exits 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace internal {
[[noreturn]] void CheckFailed(const char* file, int line, const char* condition,
                              const std::string& message);

// Collects `MC_CHECK(x) << "why"` text, then aborts.
class CheckFailure {
 public:
  CheckFailure(const char* file, int line, const char* condition)
      : file_(file), line_(line), condition_(condition) {}
  [[noreturn]] ~CheckFailure() { CheckFailed(file_, line_, condition_, stream_.str()); }
  template <typename T>
  CheckFailure& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }

 private:
  const char* file_;
  int line_;
  const char* condition_;
  std::ostringstream stream_;
};

struct Voidify {
  void operator&(const CheckFailure&) {}
};
}  // namespace internal

}  // namespace mc

// A broken invariant is a bug: abort with the condition and a message.
#define MC_CHECK(condition) \
  (condition)               \
      ? (void)0             \
      : ::mc::internal::Voidify() & ::mc::internal::CheckFailure(__FILE__, __LINE__, #condition)
