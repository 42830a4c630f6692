#pragma once
// SIGINT, SIGTERM and SIGHUP during a run. The first one only raises a flag:
// the step loop sees it after the current step, writes a checkpoint of the
// next step's start, flushes every output and records the interruption, so
// nothing computed is lost and `--restart` continues bit for bit. A second
// signal ends the process at once (exit 128 + signal), for a user who will
// not wait. SIGPIPE is ignored meanwhile: a closed terminal or pipe must not
// kill a run over a progress line. SIGKILL cannot be caught: after it the
// folder holds what the last flush and the last checkpoint wrote.
#include <csignal>
#include <string>

namespace cntdem {

class InterruptScope {
 public:
  InterruptScope();   // installs the handlers and clears any earlier signal
  ~InterruptScope();  // puts the previous handlers back
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

  // The signal received since the scope began, or 0.
  static int pending();
  // "SIGINT", "SIGTERM", "SIGHUP", or "signal N".
  static std::string name(int signal);
  // Test hook: behave as if `signal` had arrived.
  static void raise_for_test(int signal);

 private:
  struct sigaction old_int_ {
  }, old_term_{}, old_hup_{}, old_pipe_{};
};

}  // namespace cntdem
