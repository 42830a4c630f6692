#pragma once
// A test hook for the NaN trap: poison one element with a NaN right after a
// named effect ran at a given step, so tests can check that the trap reports
// the element, the step and the effect. Never set in normal runs.
#include <string>

namespace cntdem {

struct FaultInjection {
  long step = -1;  // < 0: off
  int element = 0;
  std::string effect;  // "bonds", "vdw", "actions" (force poisoned) or "integration" (position poisoned)
  bool armed() const { return step >= 0; }
};

}  // namespace cntdem
