# Shared by the perf/stability case scripts whose measurement is a unit test
# (cases 6-10: the test suite holds the full version, fast enough for every
# build): builds the test program, runs it with a filter, and writes the
# verdict for perf/stability/run.sh from its exit code and the numbers it
# prints (every printed line that is not gtest's own).
# usage (from a case script, with run.sh's environment):
#   run_gtest_case <case> <title> <criterion> <target> [gtest filter]
run_gtest_case() {
  local case=$1 title=$2 criterion=$3 target=$4 filter=${5:-*}
  local root build
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
  build=${BUILD_DIR:-$root/build}
  [ -n "${CNTDEM_SKIP_BUILD:-}" ] || bash "$root/scripts/build.sh" "$target" >&2 || return 1
  local log=${CNTDEM_STABILITY_OUT:-/tmp}/$target.log
  export OMP_PROC_BIND=false OMP_WAIT_POLICY=passive
  local rc=0
  "$build/tests/$target" --gtest_filter="$filter" > "$log" 2>&1 || rc=$?
  cat "$log"
  /usr/bin/python3 - "$CNTDEM_RESULT" "$case" "$title" "$criterion" "$target" "$filter" "$rc" "$log" <<'PY'
import json, re, sys
result, case, title, criterion, target, filt, rc, log = sys.argv[1:]
lines = open(log, errors="replace").read().splitlines()
gtest = re.compile(r"^\[(=+|-+|\s*(RUN|OK|PASSED|FAILED|SKIPPED)\s*)\]")
tagged = re.compile(r"^\[ (\w+) \] (.*)$")  # a line a test prints per backend: "[ Serial ] ..."
numbers, backends = [], {}
for l in lines:
    l = l.strip()
    if not l or gtest.match(l) or l.startswith(("Note:", "Kokkos", "OMP", "Running main")) or "Failure" in l:
        continue
    m = tagged.match(l)
    text = m.group(2) if m else l
    if text not in numbers:
        numbers.append(text)
    if m:
        backends.setdefault(text, []).append(m.group(1))
# the same numbers on every backend are listed once, with the backends that gave them
numbers = [f"{t} [{', '.join(backends[t])}]" if t in backends else t for t in numbers]
passed = int(re.search(r"\[  PASSED  \] (\d+)", "\n".join(lines)).group(1)) if "[  PASSED  ]" in "\n".join(lines) else 0
failed = sorted({l[13:].split(" ")[0] for l in lines if l.startswith("[  FAILED  ] ") and "listed below" not in l})
res = f"{passed} tests passed" + (f", FAILED: {', '.join(failed)}" if rc != "0" else "") + ("; " + "; ".join(numbers) if numbers else "")
json.dump({"case": case, "title": title, "criterion": criterion, "result": res, "pass": rc == "0",
           "command": f"build/tests/{target} --gtest_filter='{filt}'", "details": {"printed": numbers}},
          open(result, "w"), indent=2)
PY
  return 0
}
