#!/bin/sh
# The checkpoint/restart command line as a user meets it: a run writes
# checkpoint.h5; `cntdem run --restart CKPT` (no scene: the stored one)
# continues it to the end; a truncated checkpoint and a file that is not one
# are refused with the file named and a non-zero exit, and the run folder
# they point at keeps every file unchanged.
# usage: cli_restart.sh CNTDEM_BINARY
set -u
bin=$1
work=$(mktemp -d "${TMPDIR:-/tmp}/cntdem_cli_restart.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cat > "$work/scene.toml" <<'TOML'
[scene]
name = "cli-restart"
effects = ["bonds", "vdw", "local_damping"]
[[tube]]
name = "a"
preset = "paper-mwcnt"
elements = 8
[[tube]]
name = "b"
preset = "paper-mwcnt"
elements = 8
center = ["0 A", "24 A", "0 A"]
[[stage]]
steps = 300
[output]
thermo_every = 50
checkpoint_every = 100
lammps_dump = false
TOML
"$bin" run "$work/scene.toml" --backend serial --quiet --no-plots --out "$work/first" || fail "first run"
[ -s "$work/first/checkpoint.h5" ] || fail "no checkpoint.h5"
# checkpoints at steps 0, 100 and 200 (none at the end: a run cannot go on past its last stage)
"$bin" run --restart "$work/first/checkpoint.h5" --backend serial --quiet --no-plots --out "$work/cont" || fail "restart"
/usr/bin/python3 - "$work" <<'PY' || fail "the restarted run differs"
import json, sys
w = sys.argv[1]
a, b = (json.load(open(f"{w}/{d}/run.json")) for d in ("first", "cont"))
assert a["checkpoint"]["step"] == 200, a["checkpoint"]
assert b["status"] == "completed", b["status"]
assert b["restarted_from"]["step"] == 200, b["restarted_from"]
assert b["steps_this_run"] == 100, b["steps_this_run"]
assert a["final"] == b["final"], (a["final"], b["final"])
PY
before=$(cd "$work/first" && md5sum * 2>/dev/null)
head -c 2000 "$work/first/checkpoint.h5" > "$work/truncated.h5"
for bad in "$work/truncated.h5" "$work/scene.toml"; do
  msg=$("$bin" run --restart "$bad" --backend serial --quiet --no-plots --out "$work/first" 2>&1)
  rc=$?
  [ $rc -ne 0 ] || fail "restart from $bad succeeded"
  echo "$msg" | grep -q "checkpoint $bad: " || fail "message does not name $bad: $msg"
  echo "refused: $msg"
done
after=$(cd "$work/first" && md5sum * 2>/dev/null)
[ "$before" = "$after" ] || fail "files of the run folder changed"
[ ! -e "$work/first/previous.1" ] || fail "the refused restart moved the previous run"
echo "cli restart: ok"
