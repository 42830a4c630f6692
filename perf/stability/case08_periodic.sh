#!/usr/bin/env bash
# Stability case 8: a bond and a vdW pair across the periodic boundary give
# the forces of the unwrapped copy to 1e-13 (tests/test_periodic.cpp).
set -euo pipefail
source "$(dirname "$0")/gtest_case_common.sh"
run_gtest_case 8 "periodic boundaries" \
  "forces, torques and vdW energy of a bond and a vdW pair across the boundary equal the unwrapped copy to 1e-13 of the largest" \
  test_periodic
