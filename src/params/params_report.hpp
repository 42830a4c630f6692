// Human-readable report of every TubeParams value with units, laid out like the paper's
// Tables 1-3 plus the derived quantities; used by `cntdem params`.
#pragma once

#include <string>

#include "params/tube_params.hpp"

namespace cntdem {

// For the "paper-mwcnt" preset each row also shows the paper's printed value (or a hand estimate
// from its equations) and the relative difference, with a note where they disagree beyond rounding.
// Evaluates Eq. (2) at D0 (about 2 ms) for the Eq. (1) accuracy line.
std::string params_report(const TubeParams& p);

}  // namespace cntdem
