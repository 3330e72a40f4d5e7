#pragma once

#include <hdf5.h>

#include <utility>

namespace mc::h5 {

// Owns one HDF5 identifier and closes it with `CloseFunction` (H5Fclose,
// H5Dclose, ...) when destroyed. Move-only; an empty handle holds
// H5I_INVALID_HID. Errors of the close in the destructor are ignored (a file
// that must be complete is closed explicitly with File::Close, which checks).
template <herr_t (*CloseFunction)(hid_t)>
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { Reset(); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      Reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
    }
    return *this;
  }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  explicit operator bool() const { return valid(); }

  // Gives up ownership without closing.
  hid_t Release() { return std::exchange(id_, H5I_INVALID_HID); }

  // Closes now (ignoring errors); returns the close function's result (0 when empty).
  herr_t Reset() {
    herr_t result = 0;
    if (id_ >= 0) result = CloseFunction(id_);
    id_ = H5I_INVALID_HID;
    return result;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

using FileHandle = Handle<H5Fclose>;
using GroupHandle = Handle<H5Gclose>;
using DatasetHandle = Handle<H5Dclose>;
using DataspaceHandle = Handle<H5Sclose>;
using DatatypeHandle = Handle<H5Tclose>;
using AttributeHandle = Handle<H5Aclose>;
using PropertyListHandle = Handle<H5Pclose>;
using ObjectHandle = Handle<H5Oclose>;

}  // namespace mc::h5
