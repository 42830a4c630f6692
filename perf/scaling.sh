#!/usr/bin/env bash
# Scaling benchmark (see perf/scaling.py). Builds cntdem
# first unless CNTDEM_BIN names a binary. Results: perf/results/scaling_<backend>.*
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[[ -n "${CNTDEM_BIN:-}" ]] || bash "$root/scripts/build.sh" cntdem >&2
source "$root/perf/pick_python.sh"
exec "$PY" "$root/perf/scaling.py" "$@"
