#!/usr/bin/env bash
# Stability case 6: tubes created crossing through each other (D <= 0) and
# head-on impacts at 10x (and 100x) the 300 K thermal speed give finite
# forces, separate, and never NaN or inf (tests/test_interpenetration.cpp, on
# every backend compiled in). Run through perf/stability/run.sh. ~1 min.
set -euo pipefail
source "$(dirname "$0")/gtest_case_common.sh"
run_gtest_case 6 "interpenetration and impact" \
  "crossing at D = -1.5 and deeper: forces finite and at most 4x the core force per pair, pushed apart (damped: D > 0.25 and adhesive; undamped: beyond the cutoff); impacts at 10x and 100x v_th: rebound, D_min > -1, no NaN/inf" \
  test_interpenetration
