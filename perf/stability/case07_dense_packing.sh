#!/usr/bin/env bash
# Stability case 7: every element in a few cells (cell-list overflow) grows
# the list; the pair sets equal brute force exactly, also in periodic boxes
# of 1-3 cells per axis (tests/test_neighbor_list.cpp, every backend).
set -euo pipefail
source "$(dirname "$0")/gtest_case_common.sh"
run_gtest_case 7 "dense packing" \
  "all elements in one or two cells: the list grows (no overflow), pairs equal brute force pair for pair and in the same order; periodic boxes of 1-3 cells per axis likewise" \
  test_neighbor_list
