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
  // A failed write carries the OS message amid buffer addresses and sizes:
  // keep the message ("No space left on device").
  const std::string key = "error message = '";
  const auto at = text.find(key);
  if (at != std::string::npos) {
    const auto end = text.find('\'', at + key.size());
    if (end != std::string::npos) text = text.substr(at + key.size(), end - at - key.size());
  }
  return text.empty() ? "unknown HDF5 error" : text;
}

// HDF5 closes whatever is still open when the process exits; after a failed
// write (a full disk) that clean-up crashes inside H5D_close (HDF5 1.10.8).
// Every file here is closed explicitly, so the exit-time clean-up is turned
// off; it must be asked for before HDF5 starts, hence at load time.
inline const bool kHdf5NoExitCleanup = H5dont_atexit() >= 0;

}  // namespace cntdem::io
