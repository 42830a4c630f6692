#!/usr/bin/env bash
# Stability Case 4: large deformation (bond formulations, integrators), long version, on
# every backend compiled in. Writes perf/results/stability_case04_large_deformation.md.
# usage: perf/stability/case04_large_deformation.sh [--quick] [serial|openmp|cuda ...]
set -euo pipefail
source "$(dirname "$0")/bond_integrator_common.sh"
run_bond_integrator_case large_deformation case04_large_deformation "Case 4: large deformation" "$@"
