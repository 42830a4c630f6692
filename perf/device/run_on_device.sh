#!/usr/bin/env bash
# Runs on the GPU machine, from the folder made by scripts/package_for_device.sh
# (carried there as .devcarry): the whole test suite of the CUDA build (every
# test on Serial, OpenMP and CUDA, plus the command-line tests), the backend
# parity numbers, nvidia-smi, the device-to-device copy bandwidth and the
# paper's ring on --backend cuda. Writes under $OUT (default ./device-out):
#   test_suite.log  parity.log  nvidia_smi.txt  bandwidth_cuda.json
#   ring_cuda_run.json  summary.txt   and prints the summary table last.
#   CNTDEM_DEVICE_STEPS  which parts to run (default "tests bandwidth ring")
#   CNTDEM_CTEST_JOBS    parallel ctest jobs (default 8)
#   CNTDEM_TEST_TIMEOUT  seconds per test (default 600); CNTDEM_RING_TIMEOUT for the ring (300)
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=${OUT:-$PWD/device-out}
mkdir -p "$out"
steps=${CNTDEM_DEVICE_STEPS:-tests bandwidth ring}
work=/tmp/cntdem-device
rm -rf "$work" && mkdir -p "$work"
tar -C "$work" -xJf "$here/cntdem-cuda.tar.xz" || { echo "cannot unpack $here/cntdem-cuda.tar.xz"; exit 1; }
src=$(cat "$work/manifest/source_dir")
rel=$(cat "$work/manifest/build_dir")
echo "package: $(cat "$work/manifest/git"), packaged $(cat "$work/manifest/packaged"); repo copy here: $PWD"

# The binaries and ctest files name $src; make that path lead to the package.
if [ -L "$src" ] || [ ! -e "$src" ]; then
  mkdir -p "$(dirname "$src")" && ln -sfn "$work/tree" "$src"
else
  echo "note: $src exists here; linking only its $rel to the package"
  rm -rf "${src:?}/$rel" && ln -sfn "$work/tree/$rel" "$src/$rel"
fi
bdir=$src/$rel
bin=$bdir/cntdem

# Libraries: always ours for HDF5, toml++, cudart; the rest from this machine
# where it has them, else ours.
export LD_LIBRARY_PATH="$work/lib/always${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
mkdir -p "$work/lib/extra"
for round in 1 2 3; do
  missing=$(ldd "$bin" "$bdir"/tests/test_* 2>/dev/null | awk '/not found/{print $1}' | sort -u)
  [ -z "$missing" ] && break
  for m in $missing; do
    if [ -f "$work/lib/fallback/$m" ]; then ln -sf "$work/lib/fallback/$m" "$work/lib/extra/$m"
    else echo "missing library with no fallback: $m"; fi
  done
  export LD_LIBRARY_PATH="$work/lib/always:$work/lib/extra${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
done
echo "carried fallback libraries used: $(ls "$work/lib/extra" | tr '\n' ' ')"

{ nvidia-smi -L; nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm,clocks.max.mem --format=csv; } \
  > "$out/nvidia_smi.txt" 2>&1
cat "$out/nvidia_smi.txt"
"$bin" backends

tests_rc=skipped; parity_rc=skipped; bw_rc=skipped; ring_rc=skipped
if [[ " $steps " == *" tests "* ]]; then
  t0=$(date +%s)
  # a GPU machine may lack the picture step's python modules (set-up installs them on a
  # workstation): then the two tests that check the pictures cannot pass here, and are left out,
  # said in the log
  exclude=()
  if ! python3 -c "import matplotlib, h5py" 2> /dev/null; then
    exclude=(-E "cli_run_writes_pictures|cli_safety")
    echo "note: python3 has no matplotlib or h5py here: cli_run_writes_pictures and cli_safety are left out" |
      tee "$out/test_suite_note.txt"
  fi
  # passive waits: the command-line tests' runs take every core, beside other jobs
  (cd "$bdir" && OMP_WAIT_POLICY=passive ctest --output-on-failure -j"${CNTDEM_CTEST_JOBS:-8}" --timeout "${CNTDEM_TEST_TIMEOUT:-600}" "${exclude[@]}") > "$out/test_suite.log" 2>&1
  tests_rc=$?
  tests_s=$(( $(date +%s) - t0 ))
  tail -n 25 "$out/test_suite.log"
  (cd "$bdir" && ./tests/test_backend_parity) > "$out/parity.log" 2>&1
  parity_rc=$?
  grep "parity   \]\|OK \]\|FAILED" "$out/parity.log"
fi
if [[ " $steps " == *" bandwidth "* ]]; then
  "$bin" bandwidth --backend cuda --mib 2048 --reps 50 --out "$out/bandwidth_cuda.json" 2>&1 | tee "$out/bandwidth.log"
  bw_rc=${PIPESTATUS[0]}
fi
if [[ " $steps " == *" ring "* ]]; then
  timeout "${CNTDEM_RING_TIMEOUT:-300}" "$bin" run --backend cuda --quiet --no-plots --overwrite --out "$work/ring_cuda" > "$out/ring_cuda.log" 2>&1
  ring_rc=$?
  cp "$work/ring_cuda/run.json" "$out/ring_cuda_run.json" 2>/dev/null
  tail -n 3 "$out/ring_cuda.log"
fi

python3 - "$out" "$tests_rc" "$parity_rc" "$bw_rc" "$ring_rc" "${tests_s:-0}" <<'PY' | tee "$out/summary.txt"
import json, os, re, sys
out, tests_rc, parity_rc, bw_rc, ring_rc, tests_s = sys.argv[1:]
print("=" * 72)
print("cntdem device run summary")
smi = open(os.path.join(out, "nvidia_smi.txt")).read().splitlines()
print("card:", smi[0] if smi else "?")
log = os.path.join(out, "test_suite.log")
if os.path.exists(log):
    text = open(log).read()
    m = re.search(r"(\d+)% tests passed, (\d+) tests failed out of (\d+)", text)
    skipped = len(re.findall(r"\*\*\*Skipped|Not Run", text))
    cuda = len(re.findall(r"/Cuda\.", text))
    print(f"test suite (ctest):  {m.group(0) if m else '?'}; skipped {skipped}; "
          f"{cuda} test cases on Kokkos::Cuda; {tests_s} s; rc {tests_rc}")
plog = os.path.join(out, "parity.log")
if os.path.exists(plog):
    for l in open(plog):
        if "[ parity" in l and ("Cuda" in l or "shadow" in l):
            print("  " + l.strip())
bw = os.path.join(out, "bandwidth_cuda.json")
if os.path.exists(bw):
    b = json.load(open(bw))
    for k, v in b["methods"].items():
        print(f"copy bandwidth {k:12s} {v['GB_per_s_median']:8.1f} GB/s median, {v['GB_per_s_best']:8.1f} best "
              f"({b['view_bytes']/2**20:.0f} MiB per View, read + written)")
rr = os.path.join(out, "ring_cuda_run.json")
if os.path.exists(rr):
    r = json.load(open(rr))
    a = r.get("analysis", {})
    print(f"ring on {r['backend']} ({r.get('device')}): {r['status']}, {r['steps']} steps, wall {r['wall_time_s']:.1f} s, "
          f"{r['element_steps_per_s']:.3g} element-steps/s; radius {a.get('radius_nm', float('nan')):.2f} nm, "
          f"overlap {a.get('overlap_length_nm', float('nan')):.1f} nm")
print(f"exit codes: tests {tests_rc}, parity {parity_rc}, bandwidth {bw_rc}, ring {ring_rc}")
PY
[ "$tests_rc" = 0 ] || [ "$tests_rc" = skipped ]
