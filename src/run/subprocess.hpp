#pragma once
// Starting helper programs (the plotting scripts, the accuracy driver) without
// a shell: the arguments go to the program as they are, so no path or option,
// whatever characters it holds, is ever read as shell syntax.
#include <string>
#include <vector>

namespace cntdem {

// Runs argv[0] (a path, or a name looked up in PATH) with argv as its argument
// vector and waits for it. quiet: its standard output goes to /dev/null (its
// standard error stays, so the reason for a failure is seen).
// Returns the exit status when it exited, 128 + the signal number when a
// signal ended it, and -1 when it could not be started. Unless the result is
// 0, *error (when given) says how it ended, naming the program, e.g.
// "/usr/bin/python3 exited with status 1" or "... could not be started: No such
// file or directory".
int run_program(const std::vector<std::string>& argv, bool quiet, std::string* error = nullptr);

// The path of an executable: `name` itself when it holds a '/', else the
// first match in PATH; "" when there is none.
std::string find_program(const std::string& name);

// The Python 3 interpreter: /usr/bin/python3, else python3 from PATH; "" when
// neither exists.
std::string find_python();

// A path as a program argument: one starting with '-' gets "./" in front so
// that the program's option parser cannot take it for an option.
std::string path_argument(const std::string& path);

}  // namespace cntdem
