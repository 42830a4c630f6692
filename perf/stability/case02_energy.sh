#!/usr/bin/env bash
# Stability Case 2: energy conservation and second order (bond formulations, integrators), long version, on
# every backend compiled in. Writes perf/results/stability_case02_energy.md.
# usage: perf/stability/case02_energy.sh [--quick] [serial|openmp|cuda ...]
set -euo pipefail
source "$(dirname "$0")/bond_integrator_common.sh"
run_bond_integrator_case energy case02_energy "Case 2: energy conservation and second order" "$@"
