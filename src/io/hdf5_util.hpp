// Small helpers shared by the HDF5 files cntdem writes and reads (H5MD
// trajectory, checkpoints): an owning handle for any HDF5 id and the reason
// HDF5 gives for a failure, on one line.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <string>
#include <utility>

namespace cntdem::io {

// Owns one HDF5 identifier of any kind; H5Idec_ref closes any kind of id.
class Handle {
public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(Handle&& other) noexcept : id_(other.release()) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = other.release();
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }

  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }
  hid_t release() { return std::exchange(id_, H5I_INVALID_HID); }
  void reset() {
    if (id_ >= 0) H5Idec_ref(id_);
    id_ = H5I_INVALID_HID;
  }

private:
  hid_t id_ = H5I_INVALID_HID;
};

// The most specific description on HDF5's error stack (for a failed open it
// carries the OS error), on one line; clears the stack.
inline std::string hdf5_reason() {
  std::string text;
  auto innermost = [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
    if (e->desc && *e->desc) *static_cast<std::string*>(out) = e->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, innermost, &text);
  H5Eclear2(H5E_DEFAULT);
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text.empty() ? "unknown HDF5 error" : text;
}

} // namespace cntdem::io
