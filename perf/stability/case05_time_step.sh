#!/usr/bin/env bash
# Stability Case 5: time step (bond formulations, integrators), long version, on
# every backend compiled in. Writes perf/results/stability_case05_time_step.md.
# usage: perf/stability/case05_time_step.sh [--quick] [serial|openmp|cuda ...]
set -euo pipefail
source "$(dirname "$0")/bond_integrator_common.sh"
run_bond_integrator_case time_step case05_time_step "Case 5: time step" "$@"
