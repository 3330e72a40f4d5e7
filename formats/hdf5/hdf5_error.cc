#include "formats/hdf5/hdf5_error.h"

#include <hdf5.h>

#include <vector>

#include "core/util/error.h"
#include "formats/hdf5/plugins.h"

namespace mc::h5 {
namespace {

struct StackText {
  std::vector<std::string> parts;
};

std::string MessageText(hid_t message_id) {
  char buffer[256] = {0};
  if (H5Eget_msg(message_id, nullptr, buffer, sizeof(buffer)) < 0) return "";
  return buffer;
}

herr_t CollectEntry(unsigned /*index*/, const H5E_error2_t* entry, void* client_data) {
  auto* text = static_cast<StackText*>(client_data);
  std::string part = entry->desc != nullptr ? entry->desc : "";
  if (part.empty()) part = MessageText(entry->min_num);
  if (part.empty()) return 0;
  for (const std::string& seen : text->parts) {
    if (seen == part) return 0;
  }
  text->parts.push_back(part);
  return 0;
}

}  // namespace

void SilenceErrorPrinting() {
  thread_local bool silenced = false;
  if (silenced) return;
  PrepareLibrary();  // before this thread's first HDF5 call (plugins.h)
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  silenced = true;
}

std::string TakeErrorStack() {
  SilenceErrorPrinting();
  hid_t stack = H5Eget_current_stack();  // a copy; the current stack is cleared
  if (stack < 0) return "";
  StackText text;
  H5Ewalk2(stack, H5E_WALK_DOWNWARD, CollectEntry, &text);
  H5Eclose_stack(stack);
  // The outermost entry says what was attempted, the innermost why it failed;
  // the layers between are HDF5's internals.
  if (text.parts.empty()) return "";
  if (text.parts.size() == 1) return text.parts[0];
  return text.parts.front() + ": " + text.parts.back();
}

void ThrowWithStack(const std::string& file, const std::string& place, const std::string& problem,
                    const std::string& remedy) {
  ThrowWithTakenStack(file, place, problem, TakeErrorStack(), remedy);
}

void ThrowWithTakenStack(const std::string& file, const std::string& place,
                         const std::string& problem, const std::string& stack,
                         const std::string& remedy) {
  throw InputError(file, place, stack.empty() ? problem : problem + " (HDF5: " + stack + ")",
                   remedy);
}

}  // namespace mc::h5
