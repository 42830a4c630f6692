#include "run/interrupt.hpp"

#include <unistd.h>

namespace cntdem {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int sig) {
  if (g_signal != 0) _exit(128 + sig);  // the second one: at once (async-signal-safe)
  g_signal = sig;
}

void install(int sig, void (*handler)(int), struct sigaction* old) {
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // file writes and waits go on; the loop polls the flag
  sigaction(sig, &sa, old);
}

}  // namespace

InterruptScope::InterruptScope() {
  g_signal = 0;
  install(SIGINT, on_stop_signal, &old_int_);
  install(SIGTERM, on_stop_signal, &old_term_);
  install(SIGHUP, on_stop_signal, &old_hup_);
  install(SIGPIPE, SIG_IGN, &old_pipe_);
}

InterruptScope::~InterruptScope() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
  sigaction(SIGHUP, &old_hup_, nullptr);
  sigaction(SIGPIPE, &old_pipe_, nullptr);
}

int InterruptScope::pending() { return g_signal; }

void InterruptScope::raise_for_test(int signal) { g_signal = signal; }

std::string InterruptScope::name(int signal) {
  switch (signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGHUP: return "SIGHUP";
    default: return "signal " + std::to_string(signal);
  }
}

}  // namespace cntdem
