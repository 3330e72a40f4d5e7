#include "core/util/error.h"

namespace mc {
namespace {

std::string ComposeMessage(const std::string& file, const std::string& place,
                           const std::string& problem, const std::string& remedy) {
  std::string message;
  if (!file.empty()) message += file + ": ";
  if (!place.empty()) message += place + ": ";
  message += problem;
  if (!remedy.empty()) message += ". Fix: " + remedy;
  return message;
}

}  // namespace

InputError::InputError(std::string file, std::string place, std::string problem, std::string remedy)
    : std::runtime_error(ComposeMessage(file, place, problem, remedy)),
      file_(std::move(file)),
      place_(std::move(place)),
      problem_(std::move(problem)),
      remedy_(std::move(remedy)) {}

namespace internal {

void CheckFailed(const char* file, int line, const char* condition, const std::string& message) {
  std::fprintf(stderr, "internal error (a bug, please report it): %s:%d: check failed: %s%s%s\n",
               file, line, condition, message.empty() ? "" : ": ", message.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace internal
}  // namespace mc
