#!/usr/bin/env bash
# Stability Case 1: conservation of momenta, force and torque sums (bond formulations, integrators), long version, on
# every backend compiled in. Writes perf/results/stability_case01_conservation.md.
# usage: perf/stability/case01_conservation.sh [--quick] [serial|openmp|cuda ...]
set -euo pipefail
source "$(dirname "$0")/bond_integrator_common.sh"
run_bond_integrator_case conservation case01_conservation "Case 1: conservation of momenta, force and torque sums" "$@"
