#!/bin/sh
# Hostile and unlucky input through the command line (issue 12): output
# folders whose names hold quotes and shell syntax run nothing and still get
# their pictures; empty names, a missing option value, a --set with a newline,
# a FIFO as scene file and a --mib beyond free memory are refused with a
# message and a non-zero exit; DIR/scene.toml of a run with --set overrides
# reruns the same physics.
# usage: cli_safety.sh CNTDEM_BINARY SOURCE_DIR
set -u
bin=$1
src=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/cntdem_cli_safety.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cd "$work" || fail "cannot enter $work"
export OMP_PROC_BIND=false
pictures=0
[ -x /usr/bin/python3 ] && pictures=1
no_pwned() { [ -z "$(find "$work" -name 'PWNED*' -print)" ] || fail "a shell ran the folder name: $(find "$work" -name 'PWNED*')"; }
# refused CMD...: exit status != 0 and the message holds $want
refused() {
  msg=$("$@" 2>&1)
  rc=$?
  [ $rc -ne 0 ] || fail "accepted: $*"
  echo "$msg" | grep -qF -- "$want" || fail "message of '$*' lacks '$want': $msg"
  echo "refused ($rc): $(echo "$msg" | head -1)"
}

# 1. folder names with quotes and shell syntax: the run completes, its pictures are there, nothing else runs
for dir in "o';touch PWNED;'" "it's" 'q"$(touch PWNED2)`touch PWNED3`'; do
  "$bin" run "$src/configs/stretch.toml" --quiet --backend serial --out "$dir" > out.log 2>&1 || { cat out.log; fail "run into $dir"; }
  grep -q "picture step failed" out.log && { cat out.log; fail "picture step failed for $dir"; }
  [ -s "$dir/run.json" ] || fail "no run.json in $dir"
  if [ $pictures = 1 ]; then
    [ -s "$dir/energy_history.png" ] && [ -s "$dir/configuration.png" ] || fail "no pictures in $dir: $(ls "$dir")"
  fi
  no_pwned
  echo "ran into: $dir"
done

# 2. fig3 into such a folder writes fig3.csv and fig3.png there and nothing else
odd="f'ig\";touch PWNED;'\$(touch PWNED4)"
"$bin" fig3 --out "$odd" > out.log 2>&1 || { cat out.log; fail "fig3 --out $odd"; }
[ -s "$odd/fig3.csv" ] || fail "no fig3.csv"
if [ $pictures = 1 ]; then
  [ -s "$odd/fig3.png" ] || { cat out.log; fail "no fig3.png"; }
  [ "$(ls "$odd" | tr '\n' ' ')" = "fig3.csv fig3.png " ] || fail "fig3 wrote more: $(ls "$odd")"
fi
no_pwned
echo "fig3 into: $odd"

# 3. empty names and missing values
want="--out needs a folder name"; refused "$bin" run "$src/configs/stretch.toml" --quiet --out ""
want="--restart needs a checkpoint file"; refused "$bin" run --restart "" --quiet
want="--out needs a folder name"; refused "$bin" fig3 --out ""
want="--out needs a value"; refused "$bin" fig3 --out
want="the scene file name is empty"; refused "$bin" run "" --quiet
[ ! -e "$work/out" ] || fail "a refused command wrote out/"

# 4. a --set value is one line: a newline would smuggle in another key
want="contains a newline"; refused "$bin" run "$src/configs/stretch.toml" --quiet --no-plots --out nl \
  --set "$(printf 'scene.description="a"\nstage[0].steps=5')"
[ ! -e nl ] || fail "the refused run made its folder"

# 5. a FIFO as scene file is refused at once (no writer would ever come)
mkfifo fifo.toml || fail "mkfifo"
start=$(date +%s)
want="is not a regular file (it is a FIFO)"; refused timeout 30 "$bin" run fifo.toml --quiet
[ $(( $(date +%s) - start )) -lt 20 ] || fail "the FIFO was waited on"
want="is not a regular file (it is a device)"; refused "$bin" generate /dev/zero

# 6. bandwidth --mib beyond free memory is refused before allocating
avail_mib=$(awk '/^MemAvailable:/ { printf "%d", $2 / 1024 }' /proc/meminfo)
if [ -n "$avail_mib" ] && [ "$avail_mib" -lt 131072 ]; then
  want="--mib 65536: two Views of 65536 MiB each need 131072 MiB"; refused "$bin" bandwidth --backend serial --mib 65536
else
  echo "skipped: bandwidth --mib 65536 (${avail_mib:-?} MiB free: it fits)"
fi

# 7. DIR/scene.toml of a run with overrides reruns the same physics
"$bin" run "$src/configs/stretch.toml" --quiet --no-plots --backend serial --out first \
  --set damping.local_alpha=0.6 --set 'stage[0].action[1].value=["5 eV/A", "1 eV/A", "0 eV/A"]' \
  --set "scene.description=it's \"odd\" # not a comment" > out.log 2>&1 || { cat out.log; fail "run with --set"; }
"$bin" run first/scene.toml --quiet --no-plots --backend serial --out again > out.log 2>&1 || { cat out.log; fail "rerun of first/scene.toml"; }
if [ -x /usr/bin/python3 ]; then
  /usr/bin/python3 - <<'PY' || fail "the rerun of scene.toml differs"
import json
a, b = (json.load(open(f"{d}/run.json")) for d in ("first", "again"))
for k in ("final", "analysis", "steps", "dt_ps", "elements", "model"):
    assert a[k] == b[k], (k, a[k], b[k])
assert a["final"]["step"] > 0 and a["analysis"]["transverse_displacement_A"] != 0, a["analysis"]
PY
else
  cmp -s first/scene.toml again/scene.toml || grep -q "local_alpha = 0.6" again/scene.toml || fail "scene.toml lost the overrides"
fi
echo "cli safety: ok"
