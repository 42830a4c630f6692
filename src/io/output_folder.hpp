// The folder a run writes into, and the only way the run writes into it.
//
// - One run per folder: the folder's lock file (.cntdem.lock, flock) is held
//   for the whole run; a second run is refused, naming the running process.
//   The kernel drops the lock when the process ends, however it ends.
// - Nothing is written through a link: an entry named like an output that is
//   not a regular file (a symbolic link, a FIFO, a folder) is refused up front
//   with the reason, and every file is created fresh and exclusively
//   (O_CREAT | O_EXCL | O_NOFOLLOW, relative to the folder), so a link planted
//   during the run makes the create fail instead of being followed.
// - Every write is checked: records are written to NAME.tmp, checked to the
//   last byte and the close, then renamed over NAME, so a failed write leaves
//   the previous NAME as it was.
// - A little space is set aside at the start (.cntdem.reserve) and given back
//   before the final record is written, so a run that fills the disk can
//   still say why it ended.
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace cntdem::io {

// A folder that cannot be used, or a write into it that failed; says which
// file and why.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class OutputFolder {
 public:
  // Creates `dir` (and its parents), takes its lock and checks that none of
  // `output_names` exists there as anything but a regular file. Throws
  // OutputError naming the folder and the reason.
  OutputFolder(const std::string& dir, const std::vector<std::string>& output_names);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  const std::string& path() const { return dir_; }
  std::string file(const std::string& name) const { return dir_ + "/" + name; }

  // NAME.tmp, checked, then renamed over NAME; on failure NAME is untouched.
  void write_atomically(const std::string& name, const std::string& content) const;
  // A new, empty NAME opened for writing (see above: never through a link).
  std::FILE* create_stream(const std::string& name) const;
  // Gives the reserved space back (before the last record of a run).
  void release_reserve();

 private:
  std::string dir_;
  int dir_fd_ = -1;
  int lock_fd_ = -1;
  bool reserved_ = false;
};

// Removes `path` if it exists as a file or link (never following it), so the
// caller can create it exclusively (HDF5: H5F_ACC_EXCL). A folder of that
// name is an error.
void remove_for_exclusive_create(const std::string& path);

// The entry `name` in `dir` when it is not a regular file: "a symbolic link
// to /etc/passwd", "a FIFO", ...; "" when it is a regular file or absent.
std::string irregular_entry(const std::string& dir, const std::string& name);

}  // namespace cntdem::io
