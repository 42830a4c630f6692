#!/usr/bin/env bash
# On the GPU machine, from the repo root with the package in .devcarry
# (scripts/package_for_device.sh): the speed targets on CUDA (perf/speed_targets.py,
# both model presets) within CNTDEM_BUDGET seconds (default 520). Unpacks the
# package unless run_on_device.sh already did on this machine. Everything lands
# in $OUT/speed.tar.gz (and $OUT/speed/, for a glance).
set -uo pipefail
final=${OUT:-$PWD/device-out}; out=/tmp/speed; rm -rf "$out"; mkdir -p "$out" "$final"
w=/tmp/cntdem-device
[ -f $w/manifest/source_dir ] || CNTDEM_DEVICE_STEPS=none bash .devcarry/run_on_device.sh > "$out/unpack.log" 2>&1
bdir=$(cat $w/manifest/source_dir)/$(cat $w/manifest/build_dir)
export LD_LIBRARY_PATH=$w/lib/always:$w/lib/extra
export CNTDEM_BIN=$bdir/cntdem
echo "package: $(cat $w/manifest/git)"
nvidia-smi -L > "$out/nvidia_smi.txt" 2>&1; cat "$out/nvidia_smi.txt"
"$CNTDEM_BIN" backends > "$out/backends.txt" 2>&1
t0=$(date +%s)
python3 perf/speed_targets.py --backend cuda --budget "${CNTDEM_BUDGET:-520}" --out "$out/gpu" > "$out/speed.log" 2>&1
echo "speed_targets rc $? ($(( $(date +%s) - t0 )) s)"
cat "$out/gpu/speed_targets_cuda.md" 2>/dev/null | head -40
tar -C /tmp -czf "$final/speed.tar.gz" speed
mkdir -p "$final/speed" && cp "$out"/gpu/* "$out"/*.txt "$out/speed.log" "$final/speed/" 2>/dev/null
ls -la "$final"
