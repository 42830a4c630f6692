#include "io/output_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>

namespace cntdem::io {
namespace {

constexpr const char* kLockName = ".cntdem.lock";
constexpr const char* kReserveName = ".cntdem.reserve";
// Room for the final run record when the disk is full (a record is ~10 kB).
constexpr off_t kReserveBytes = 256 * 1024;

std::string os_error(int err) { return std::strerror(err); }

// Every byte of `data`, through interruptions and short writes.
bool write_all(int fd, const char* data, std::size_t size, int& err) {
  while (size > 0) {
    const ssize_t w = ::write(fd, data, size);
    if (w < 0) {
      if (errno == EINTR) continue;
      err = errno;
      return false;
    }
    data += w;
    size -= static_cast<std::size_t>(w);
  }
  return true;
}

// Removes `name` in the folder if it is there (a link itself, never its target).
void unlink_entry(int dir_fd, const std::string& name, const std::string& shown) {
  if (::unlinkat(dir_fd, name.c_str(), 0) != 0 && errno != ENOENT)
    throw OutputError(shown + ": cannot remove the old file: " + os_error(errno));
}

// A new regular file, created exclusively and never through a link.
int create_exclusive(int dir_fd, const std::string& name, const std::string& shown) {
  unlink_entry(dir_fd, name, shown);
  const int fd = ::openat(dir_fd, name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int e = errno;
    throw OutputError(
        shown + ": cannot create the file: " + os_error(e) +
        (e == EEXIST ? " (something was created under this name meanwhile; is another program writing here?)" : ""));
  }
  return fd;
}

std::string now_text() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[64];
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string describe_irregular(const struct stat& st, const std::string& path) {
  if (S_ISLNK(st.st_mode)) {
    char target[4096];
    const ssize_t k = ::readlink(path.c_str(), target, sizeof target - 1);
    return k >= 0 ? "a symbolic link to " + std::string(target, static_cast<std::size_t>(k)) : "a symbolic link";
  }
  if (S_ISDIR(st.st_mode)) return "a folder";
  if (S_ISFIFO(st.st_mode)) return "a FIFO";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) return "a device";
  return "not a regular file";
}

}  // namespace

std::string irregular_entry(const std::string& dir, const std::string& name) {
  const std::string path = dir + "/" + name;
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return "";
  return S_ISREG(st.st_mode) ? "" : describe_irregular(st, path);
}

void remove_for_exclusive_create(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return;
  if (S_ISDIR(st.st_mode)) throw OutputError(path + ": is a folder, not a file cntdem may replace");
  if (::unlink(path.c_str()) != 0 && errno != ENOENT)
    throw OutputError(path + ": cannot remove the old file: " + os_error(errno));
}

OutputFolder::OutputFolder(const std::string& dir, const std::vector<std::string>& output_names) : dir_(dir) {
  const std::string where = "output folder '" + dir + "'";
  if (dir.empty()) throw OutputError("the output folder name is empty");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw OutputError(where + ": cannot create it: " + ec.message());
  dir_fd_ = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd_ < 0) throw OutputError(where + ": cannot open it: " + os_error(errno));
  try {
    // The lock first: a running run's folder is not even inspected.
    lock_fd_ = ::openat(dir_fd_, kLockName, O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (lock_fd_ < 0) {
      const int e = errno;
      if (e == ELOOP) throw OutputError(where + ": its lock file " + kLockName + " is a symbolic link; remove it");
      throw OutputError(where + ": not writable (cannot create its lock file " + kLockName + ": " + os_error(e) + ")");
    }
    if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      if (e != EWOULDBLOCK) throw OutputError(where + ": cannot lock it: " + os_error(e));
      char buf[512] = {0};
      const ssize_t k = ::pread(lock_fd_, buf, sizeof buf - 1, 0);
      std::string holder = k > 0 ? std::string(buf, static_cast<std::size_t>(k)) : std::string();
      for (char& c : holder)
        if (c == '\n') c = ' ';
      while (!holder.empty() && holder.back() == ' ') holder.pop_back();
      throw OutputError(where + " is in use by another cntdem run (" + (holder.empty() ? "process unknown" : holder) +
                        "); wait until it ends, or choose another --out");
    }
    const std::string me = "pid " + std::to_string(::getpid()) + ", started " + now_text() + "\n";
    int err = 0;
    if (::ftruncate(lock_fd_, 0) != 0 || !write_all(lock_fd_, me.data(), me.size(), err))
      throw OutputError(where + ": cannot write its lock file: " + os_error(err ? err : errno));

    for (const auto& name : output_names) {
      const std::string what = irregular_entry(dir, name);
      if (!what.empty())
        throw OutputError(where + ": '" + name + "' there is " + what +
                          "; cntdem writes its outputs only as regular files inside the folder, never through a link "
                          "or into a special file. Remove it, or choose another --out");
    }

    // Proves the folder writable (root passes permission checks, a read-only
    // file system does not) and keeps room for the last record.
    const int fd = create_exclusive(dir_fd_, kReserveName, file(kReserveName));
    const int fe = ::posix_fallocate(fd, 0, kReserveBytes);
    ::close(fd);
    reserved_ = fe == 0;
    if (!reserved_) ::unlinkat(dir_fd_, kReserveName, 0);  // too full to set room aside: the run goes on without it
  } catch (const OutputError& e) {
    if (lock_fd_ >= 0) ::close(lock_fd_);
    ::close(dir_fd_);
    lock_fd_ = dir_fd_ = -1;
    const std::string msg = e.what();
    // "cannot create the file: Permission denied" reads better as the folder's fault
    if (msg.find(kReserveName) != std::string::npos) throw OutputError(where + ": not writable (" + msg + ")");
    throw;
  }
}

OutputFolder::~OutputFolder() {
  if (dir_fd_ < 0) return;
  if (reserved_) ::unlinkat(dir_fd_, kReserveName, 0);
  ::close(lock_fd_);  // releases the lock; the file stays, empty of meaning
  ::close(dir_fd_);
}

void OutputFolder::release_reserve() {
  if (reserved_) ::unlinkat(dir_fd_, kReserveName, 0);
  reserved_ = false;
}

void OutputFolder::write_atomically(const std::string& name, const std::string& content) const {
  const std::string tmp = name + ".tmp";
  const int fd = create_exclusive(dir_fd_, tmp, file(tmp));
  int err = 0;
  const bool wrote = write_all(fd, content.data(), content.size(), err);
  if (::close(fd) != 0 && wrote) err = errno;
  if (!wrote || err != 0) {
    ::unlinkat(dir_fd_, tmp.c_str(), 0);
    throw OutputError(file(name) + ": cannot write: " + os_error(err) + " (the previous " + name +
                      ", if any, is kept)");
  }
  if (::renameat(dir_fd_, tmp.c_str(), dir_fd_, name.c_str()) != 0) {
    err = errno;
    ::unlinkat(dir_fd_, tmp.c_str(), 0);
    throw OutputError(file(name) + ": cannot replace it: " + os_error(err));
  }
}

std::FILE* OutputFolder::create_stream(const std::string& name) const {
  const int fd = create_exclusive(dir_fd_, name, file(name));
  std::FILE* f = ::fdopen(fd, "w");
  if (!f) {
    const int e = errno;
    ::close(fd);
    throw OutputError(file(name) + ": cannot open it for writing: " + os_error(e));
  }
  return f;
}

}  // namespace cntdem::io
