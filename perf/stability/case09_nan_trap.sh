#!/usr/bin/env bash
# Stability case 9, the NaN trap: a NaN injected after each effect is
# reported within one check interval with the element, the step and the
# effect; the last good state is kept as a checkpoint that restarts; the
# outputs so far stay readable (tests/test_nan_trap.cpp).
set -euo pipefail
source "$(dirname "$0")/gtest_case_common.sh"
run_gtest_case 9 "NaN trap" \
  "NaN injected into element 13 at step 137 after bonds, vdw, actions or integration: reported at the next check (<= 50 steps) with element, step and effect; checkpoint of the last good state restarts to completion; trajectory, thermo log and run.json kept" \
  test_nan_trap
