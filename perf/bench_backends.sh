#!/usr/bin/env bash
# Backend comparison benchmark (see perf/bench_backends.py). Builds cntdem
# first unless CNTDEM_BIN names a binary. Results: perf/results/backends.*
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[[ -n "${CNTDEM_BIN:-}" ]] || bash "$root/scripts/build.sh" cntdem >&2
source "$root/perf/pick_python.sh"
exec "$PY" "$root/perf/bench_backends.py" "$@"
