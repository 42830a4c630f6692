#!/usr/bin/env bash
# Second device call (after run_on_device.sh on the same warm machine, or
# alone): the CUDA scaling of film and agglomerate to 10^7 with this card's
# copy bandwidth, and stability cases 1, 3, 5 (long) and 2 (quick) on CUDA.
# Run from the repo root with the package in .devcarry
# (scripts/package_for_device.sh); it unpacks the package if run_on_device.sh
# has not. Everything lands in $OUT/dev2.tar.gz.
set -uo pipefail
# CNTDEM_DEADLINE (epoch seconds): finish before it; the scaling gets what the cases leave
deadline=${CNTDEM_DEADLINE:-$(( $(date +%s) + 580 ))}
left() { echo $(( deadline - $(date +%s) )); }
final=${OUT:-$PWD/device-out2}; out=/tmp/dev2; rm -rf "$out"; mkdir -p "$out" "$final"
w=/tmp/cntdem-device
[ -f $w/manifest/source_dir ] || CNTDEM_DEVICE_STEPS=none bash .devcarry/run_on_device.sh > "$out/unpack.log" 2>&1
bdir=$(cat $w/manifest/source_dir)/$(cat $w/manifest/build_dir)
export LD_LIBRARY_PATH=$w/lib/always:$w/lib/extra
export CNTDEM_BIN=$bdir/cntdem BUILD_DIR=$bdir CNTDEM_SKIP_BUILD=1
"$CNTDEM_BIN" backends
# this card's copy bandwidth (the machine may be an H100 or an H200)
"$CNTDEM_BIN" bandwidth --backend cuda --mib 2048 --reps 30 --out "$out/bandwidth_cuda.json" > "$out/bandwidth.log" 2>&1
nvidia-smi -L > "$out/nvidia_smi.txt" 2>&1
bw=$(python3 -c "import json,sys;print(json.load(open(sys.argv[1]))['methods']['deep_copy']['GB_per_s_median'])" "$out/bandwidth_cuda.json" 2>/dev/null || echo 0)
echo "copy bandwidth used: $bw GB/s"
for cq in case01_conservation: case03_objectivity: case05_time_step: case02_energy:--quick; do
  c=${cq%%:*}; q=${cq#*:}
  t0=$(date +%s)
  ct=$(( $(left) - 60 )); [ "$ct" -gt 60 ] && ct=60; [ "$ct" -lt 5 ] && { echo "no time left for $c"; continue; }
  timeout "$ct" bash perf/stability/$c.sh $q cuda > "$out/$c.log" 2>&1; echo "$c $q rc $? ($(( $(date +%s) - t0 )) s)"
  cp perf/results/stability_${c}*.md* "$out/" 2>/dev/null
done
t0=$(date +%s)
sc=$(( $(left) - 20 )); [ "$sc" -gt 330 ] && sc=330; echo "scaling budget $sc s"
[ "$sc" -gt 30 ] && timeout "$sc" python3 perf/scaling.py --backend cuda --generators film,agglomerate --max-n 1e7 --work 3e8 --copy-bandwidth "$bw" --out "$out/gpu" > "$out/scaling.log" 2>&1; echo "scaling rc $? ($(( $(date +%s) - t0 )) s)"
tail -n 30 "$out/scaling.log"
ls "$out" "$out/gpu" 2>/dev/null
tar -C /tmp -czf "$final/dev2.tar.gz" dev2; ls -la "$final"
