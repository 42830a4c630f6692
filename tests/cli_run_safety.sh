#!/bin/sh
# A run as a user drives it, with real signals, a full disk and two runs into
# one folder: SIGTERM and SIGHUP stop it after the current step with a
# checkpoint of that step, a record that says so and the shell's exit code
# (143, 129); the restart from that checkpoint ends where an uninterrupted run
# ends, bit for bit; a second run into a running run's folder is refused; a
# full disk (a small tmpfs where this machine lets us mount one) and a file
# size limit (ulimit -f, always) end the run with exit 1, a record that says
# why, no crash; a planted link is refused and its target untouched.
# usage: cli_run_safety.sh CNTDEM_BINARY
set -u
bin=$1
work=$(mktemp -d "${TMPDIR:-/tmp}/cntdem_cli_safety.XXXXXX")
mounted=""
cleanup() {
  [ -n "$mounted" ] && umount "$mounted" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
py=/usr/bin/python3
# status of a run.json ("" when missing or not JSON)
status() { "$py" -c 'import json,sys; print(json.load(open(sys.argv[1]))["status"])' "$1" 2>/dev/null; }
# waits until the run writing into $1 has logged $2 thermo lines (or 60 s)
wait_lines() {
  i=0
  while [ "$(grep -vc '^#' "$1/thermo.log" 2>/dev/null || echo 0)" -lt "$2" ]; do
    i=$((i + 1)); [ $i -gt 600 ] && fail "no progress in $1"; sleep 0.1
  done
}

# A film of 2000 elements: bonds, vdW, damping; a few seconds on one thread.
film="$work/film.toml"
sed -e 's/^elements = 100000 .*/elements = 2000/' -e 's/^steps = 1000 .*/steps = 6000/' \
    -e 's/^thermo_every = 100/thermo_every = 50/' -e 's/^frame_every = 500 .*/frame_every = 1000/' \
    "$(dirname "$0")/../configs/film.toml" > "$film"
opts="--backend serial --quiet --no-plots"
run() { "$bin" run "$film" $opts "$@"; }  # in the foreground (in the background $! would be a subshell)

# 1. SIGTERM mid-run, then the restart, against the whole run
run --out "$work/whole" || fail "uninterrupted run"
"$bin" run "$film" $opts --out "$work/cut" > "$work/cut.log" 2>&1 &
pid=$!
wait_lines "$work/cut" 4
kill -TERM $pid
wait $pid
rc=$?
[ $rc -eq 143 ] || fail "SIGTERM: exit $rc, expected 143 ($(cat "$work/cut.log"))"
st=$(status "$work/cut/run.json")
echo "$st" | grep -q '^interrupted (SIGTERM) at step [0-9]*$' || fail "SIGTERM: status '$st'"
grep -q 'continue it with: cntdem run --restart' "$work/cut.log" || fail "no hint how to continue: $(cat "$work/cut.log")"
"$bin" run --restart "$work/cut/checkpoint.h5" --backend serial --quiet --no-plots --out "$work/more" || fail "restart"
"$py" - "$work" <<'PY' || fail "the restarted run differs from the uninterrupted one"
import json, sys
w = sys.argv[1]
whole, cut, more = (json.load(open(f"{w}/{d}/run.json")) for d in ("whole", "cut", "more"))
step = cut["interrupted"]["step"]
assert cut["checkpoint"]["step"] == step, (cut["checkpoint"], step)
assert more["restarted_from"]["step"] == step, more["restarted_from"]
assert more["status"] == "completed" and more["steps"] == whole["steps"], more["status"]
assert more["final"] == whole["final"], (more["final"], whole["final"])
print(f"SIGTERM at step {step}; restart ends bit for bit where the whole run ends")
PY

# 2. SIGHUP: 129, and a second run into the busy folder is refused meanwhile
"$bin" run "$film" $opts --out "$work/hup" > "$work/hup.log" 2>&1 &
pid=$!
wait_lines "$work/hup" 2
msg=$(run --out "$work/hup" 2>&1)
rc=$?
[ $rc -ne 0 ] || fail "a second run into a busy folder started"
echo "$msg" | grep -q "is in use by another cntdem run (pid $pid" || fail "busy folder message: $msg"
[ ! -e "$work/hup/previous.1" ] || fail "the refused run moved the running run's files"
kill -HUP $pid
wait $pid
rc=$?
[ $rc -eq 129 ] || fail "SIGHUP: exit $rc, expected 129"
status "$work/hup/run.json" | grep -q '^interrupted (SIGHUP)' || fail "SIGHUP status: $(status "$work/hup/run.json")"

# 3. A full disk: exit 1, no crash, a record that says why
small="$work/small"
mkdir -p "$small"
if mount -t tmpfs -o size=600k tmpfs "$small" 2>/dev/null; then
  mounted=$small
  run --out "$small/run" --set output.frame_every=1 > "$work/full.log" 2>&1
  rc=$?
  [ $rc -eq 1 ] || fail "full disk: exit $rc, expected 1 ($(cat "$work/full.log"))"
  st=$(status "$small/run/run.json")
  echo "$st" | grep -q '^failed: .*No space left on device' || fail "full disk: status '$st'"
  echo "full disk: $st"
  umount "$small" && mounted=""
else
  echo "full disk: no tmpfs can be mounted here; the file size limit below covers the write errors"
fi
# ulimit -f: writes past 2 MB fail with EFBIG (SIGXFSZ ignored, as for any program)
( trap '' XFSZ; ulimit -f 4000; exec "$bin" run "$film" --backend serial --quiet --no-plots --out "$work/big" \
    --set output.frame_every=1 ) > "$work/big.log" 2>&1
rc=$?
[ $rc -eq 1 ] || fail "file size limit: exit $rc, expected 1 ($(cat "$work/big.log"))"
st=$(status "$work/big/run.json")
echo "$st" | grep -q '^failed: .*File too large' || fail "file size limit: status '$st'"
echo "file size limit: $st"

# 4. A planted link: refused, its target untouched
mkdir -p "$work/planted"
echo keep > "$work/victim"
ln -s "$work/victim" "$work/planted/trajectory.h5"
msg=$(run --out "$work/planted" 2>&1) && fail "a planted link was accepted"
echo "$msg" | grep -q "'trajectory.h5' there is a symbolic link" || fail "planted link message: $msg"
[ "$(cat "$work/victim")" = keep ] || fail "the link's target was written"
echo "cli run safety: ok"
