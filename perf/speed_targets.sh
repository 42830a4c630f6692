#!/usr/bin/env bash
# Speed targets benchmark (see perf/speed_targets.py). Builds cntdem first
# unless CNTDEM_BIN names a binary. Results: perf/results/speed_targets_<backend>.*
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[[ -n "${CNTDEM_BIN:-}" ]] || bash "$root/scripts/build.sh" cntdem >&2
source "$root/perf/pick_python.sh"
exec "$PY" "$root/perf/speed_targets.py" "$@"
