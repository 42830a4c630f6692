#!/usr/bin/env bash
# Stability Case 3: objectivity under rigid rotation (bond formulations, integrators), long version, on
# every backend compiled in. Writes perf/results/stability_case03_objectivity.md.
# usage: perf/stability/case03_objectivity.sh [--quick] [serial|openmp|cuda ...]
set -euo pipefail
source "$(dirname "$0")/bond_integrator_common.sh"
run_bond_integrator_case objectivity case03_objectivity "Case 3: objectivity under rigid rotation" "$@"
