#!/usr/bin/env bash
# On the GPU machine, from the repo root with a package made by scripts/package_for_device.sh:
# the speed targets on CUDA (perf/speed_targets.py, both model presets) within CNTDEM_BUDGET
# seconds (default 520). Everything lands in $OUT/<tag>.tar.gz (and $OUT/<tag>/, for a glance).
#   CNTDEM_PACKAGE  the package's folder (default .devcarry); it is unpacked afresh each time,
#                   so two packages (a baseline and a change) can be timed on one machine
#   CNTDEM_SPEED_TAG  the output's name (default speed)
#   CNTDEM_SPEED_ARGS more arguments for perf/speed_targets.py
set -uo pipefail
pkg=${CNTDEM_PACKAGE:-.devcarry}
tag=${CNTDEM_SPEED_TAG:-speed}
final=${OUT:-$PWD/device-out}; out=/tmp/$tag; rm -rf "$out"; mkdir -p "$out" "$final"
w=/tmp/cntdem-device
CNTDEM_DEVICE_STEPS=none bash "$pkg/run_on_device.sh" > "$out/unpack.log" 2>&1 || { cat "$out/unpack.log"; exit 1; }
bdir=$(cat $w/manifest/source_dir)/$(cat $w/manifest/build_dir)
export LD_LIBRARY_PATH=$w/lib/always:$w/lib/extra
export CNTDEM_BIN=$bdir/cntdem
echo "package: $(cat $w/manifest/git)" | tee "$out/package.txt"
nvidia-smi -L > "$out/nvidia_smi.txt" 2>&1; cat "$out/nvidia_smi.txt"
"$CNTDEM_BIN" backends > "$out/backends.txt" 2>&1
t0=$(date +%s)
# shellcheck disable=SC2086
python3 perf/speed_targets.py --backend cuda --budget "${CNTDEM_BUDGET:-520}" --out "$out/gpu" ${CNTDEM_SPEED_ARGS:-} > "$out/speed.log" 2>&1
echo "speed_targets rc $? ($(( $(date +%s) - t0 )) s)"
cat "$out/gpu/speed_targets_cuda.md" 2>/dev/null | head -40
tar -C /tmp -czf "$final/$tag.tar.gz" "$tag"
mkdir -p "$final/$tag" && cp "$out"/gpu/* "$out"/*.txt "$out/speed.log" "$final/$tag/" 2>/dev/null
ls -la "$final"
