#include "run/subprocess.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>

extern char** environ;

namespace cntdem {
namespace {

bool is_executable_file(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0;
}

// posix_spawn's helper objects, released on every path out.
struct SpawnSetup {
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attr;
  SpawnSetup() {
    posix_spawn_file_actions_init(&actions);
    posix_spawnattr_init(&attr);
  }
  ~SpawnSetup() {
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
  }
};

}  // namespace

std::string find_program(const std::string& name) {
  if (name.empty()) return "";
  if (name.find('/') != std::string::npos) return is_executable_file(name) ? name : "";
  const char* path = std::getenv("PATH");
  const std::string dirs = path ? path : "/usr/local/bin:/usr/bin:/bin";
  std::size_t at = 0;
  while (at <= dirs.size()) {
    const std::size_t colon = std::min(dirs.find(':', at), dirs.size());
    const std::string dir = dirs.substr(at, colon - at);
    // an empty entry would mean the working directory: not searched, so a
    // file dropped into the run's folder is never started by name
    if (!dir.empty() && is_executable_file(dir + "/" + name)) return dir + "/" + name;
    at = colon + 1;
  }
  return "";
}

std::string find_python() {
  if (is_executable_file("/usr/bin/python3")) return "/usr/bin/python3";
  return find_program("python3");
}

std::string path_argument(const std::string& path) { return !path.empty() && path[0] == '-' ? "./" + path : path; }

int run_program(const std::vector<std::string>& argv, bool quiet, std::string* error) {
  auto fail = [&](const std::string& what, int rc) {
    if (error) *error = what;
    return rc;
  };
  if (argv.empty() || argv[0].empty()) return fail("no program to run", -1);
  const std::string program = find_program(argv[0]);
  if (program.empty()) return fail(argv[0] + " could not be started: not found or not executable", -1);

  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  SpawnSetup s;
  if (quiet) posix_spawn_file_actions_addopen(&s.actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  // the child starts with no blocked signals and default SIGINT/SIGQUIT/SIGPIPE,
  // whatever this process (or its OpenMP threads) has set
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGQUIT);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigmask(&s.attr, &none);
  posix_spawnattr_setsigdefault(&s.attr, &defaults);
  posix_spawnattr_setflags(&s.attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);

  pid_t pid = 0;
  const int e = posix_spawn(&pid, program.c_str(), &s.actions, &s.attr, args.data(), environ);
  if (e != 0) return fail(program + " could not be started: " + std::strerror(e), -1);

  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return fail(program + ": waiting for it failed: " + std::strerror(errno), -1);
  }
  if (WIFEXITED(status)) {
    const int rc = WEXITSTATUS(status);
    if (rc != 0) fail(program + " exited with status " + std::to_string(rc), rc);
    return rc;
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = strsignal(sig);
    return fail(program + " was ended by signal " + std::to_string(sig) + " (" + (name ? name : "?") + ")", 128 + sig);
  }
  return fail(program + " ended in an unknown way (wait status " + std::to_string(status) + ")", -1);
}

}  // namespace cntdem
