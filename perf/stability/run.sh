#!/usr/bin/env bash
# The stability suite in one command: runs every
# perf/stability/caseNN_*.sh in order -- the long versions of cases 1-5, 10
# and 12, the test-suite versions of cases 6-9 (and case 11's script, from
# the precision work, whenever perf/stability/case11_*.sh exists) -- and writes
# perf/results/stability/summary.md (case, criterion, result, pass/fail, wall
# time) and perf/results/stability/summary.json, one verdict per case in
# perf/results/stability/<script>.json.
#
# A case script gets the environment
#   CNTDEM_BIN           the cntdem program (built here first)
#   CNTDEM_ROOT          the repository root
#   CNTDEM_STABILITY_OUT a folder for its run outputs
#   CNTDEM_RESULT        the JSON file to write its verdict to:
#     {"case": "12", "title": "...", "criterion": "...", "result": "...",
#      "pass": true|false, "command": "...", "details": {...}}
# and should exit 0 when it wrote a verdict (pass or fail). Without a verdict
# file the case is reported as an error with the script's last output lines.
# Usage: perf/stability/run.sh [PATTERN ...]   (e.g. 'case12*'; default: all)
# The summary always lists every verdict on record, each with its date and
# commit. CNTDEM_SKIP_BUILD=1 uses the binaries already built.
set -uo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
[ -n "${CNTDEM_SKIP_BUILD:-}" ] || bash "$root/scripts/build.sh" cntdem >&2 || exit 1
export CNTDEM_ROOT=$root
export CNTDEM_BIN=${BUILD_DIR:-$root/build}/cntdem
results=$root/perf/results
mkdir -p "$results/stability"
patterns=("$@")
[ ${#patterns[@]} -gt 0 ] || patterns=('case*')
scripts=()
for p in "${patterns[@]}"; do
  for s in "$root"/perf/stability/$p.sh; do [ -e "$s" ] && scripts+=("$s"); done
done
verdicts=()
for script in "${scripts[@]}"; do
  [ -e "$script" ] || continue
  name=$(basename "$script" .sh)
  export CNTDEM_STABILITY_OUT=$root/out/stability/$name
  export CNTDEM_RESULT=$results/stability/$name.json
  rm -f "$CNTDEM_RESULT"
  mkdir -p "$CNTDEM_STABILITY_OUT"
  echo "== $name" >&2
  start=$(date +%s)
  bash "$script" > "$CNTDEM_STABILITY_OUT/log.txt" 2>&1
  rc=$?
  end=$(date +%s)
  if [ ! -s "$CNTDEM_RESULT" ]; then
    # a script that writes its own report (perf/results/stability_<name>.md,
    # named in its output as "wrote PATH"): the verdict is its exit code and
    # its "Result on ..." lines
    /usr/bin/python3 - "$CNTDEM_RESULT" "$name" "$rc" "$CNTDEM_STABILITY_OUT/log.txt" <<'PY'
import json, re, sys
path, name, rc, log = sys.argv[1:]
text = open(log, errors="replace").read()
m = re.search(r"wrote (\S+\.md)", text)
case = re.match(r"case0*(\d+)", name)
verdict = {"case": case.group(1) if case else name, "title": name, "command": f"perf/stability/{name}.sh",
           "pass": rc == "0"}
if m:
    md = open(m.group(1), errors="replace").read()
    title = next((l[2:] for l in md.splitlines() if l.startswith("# ")), name)
    verdict["title"] = re.sub(r"^Stability\s*", "", title)
    verdict["criterion"] = f"see {m.group(1).split('/perf/')[-1] if '/perf/' in m.group(1) else m.group(1)}"
    results = [l.strip() for l in md.splitlines() if l.startswith("Result on")]
    verdict["result"] = "; ".join(results) if results else f"exit code {rc}"
    verdict["report"] = m.group(1)
else:
    tail = text.splitlines()[-8:]
    verdict["criterion"] = "(no verdict written)"
    verdict["result"] = f"exit code {rc}: " + " | ".join(tail)
json.dump(verdict, open(path, "w"), indent=2)
PY
  fi
  /usr/bin/python3 - "$CNTDEM_RESULT" "$((end - start))" "$root" <<'PY'
import datetime, json, platform, subprocess, sys
p, secs, root = sys.argv[1], int(sys.argv[2]), sys.argv[3]
git = subprocess.run(["git", "-C", root, "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True).stdout.strip()
dirty = subprocess.run(["git", "-C", root, "diff", "--quiet"]).returncode != 0
r = json.load(open(p))
r["wall_time_s"] = secs
r["date"] = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
r["git"] = git + ("-dirty" if dirty else "")
r["machine"] = f"{platform.node()}, {subprocess.run(['nproc'], capture_output=True, text=True).stdout.strip()} cores"
json.dump(r, open(p, "w"), indent=2)
print(("PASS" if r.get("pass") else "FAIL") + f"  case {r['case']}: {r['result']} ({secs} s)")
PY
  verdicts+=("$CNTDEM_RESULT")
done
# The summary lists every verdict on record (this run's and earlier ones:
# each row says when and at which commit it was measured).
/usr/bin/python3 - "$results" <<'PY'
import glob, json, re, sys
out = sys.argv[1]
def order(f):
    m = re.match(r"case0*(\d+)", f.split("/")[-1])
    return (int(m.group(1)) if m else 99, f)
files = sorted((f for f in glob.glob(f"{out}/stability/case*.json")), key=order)
# verdicts only: a case may keep its raw numbers beside them (case11_precision_data.json)
rows = [d for d in (json.load(open(f)) for f in files) if isinstance(d, dict) and "case" in d]
json.dump(rows, open(f"{out}/stability/summary.json", "w"), indent=2)
with open(f"{out}/stability/summary.md", "w") as f:
    f.write("# Stability suite\n\n")
    f.write("Written by `perf/stability/run.sh`; one row per case script, each from its latest run "
            "(date, commit and machine per row).\n\n")
    f.write("| case | criterion | result | pass/fail | wall time | measured |\n|---|---|---|---|---|---|\n")
    for r in rows:
        res = str(r.get("result", "")).replace("|", "\\|")
        f.write(f"| {r['case']}: {r.get('title', '')} | {r.get('criterion', '')} | {res} | "
                f"{'pass' if r.get('pass') else '**fail**'} | {r.get('wall_time_s', '?')} s | "
                f"{r.get('date', '?')}, git {r.get('git', '?')}, {r.get('machine', '?')} |\n")
    f.write("\nPer-case details: perf/results/stability/<script>.json; run outputs: out/stability/<script>/\n")
print(open(f"{out}/stability/summary.md").read())
PY
