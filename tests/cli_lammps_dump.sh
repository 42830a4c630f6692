#!/bin/sh
# LAMMPS itself reads trajectory.dump: a two-tube run (open x and y, periodic
# z) writes it; LAMMPS (Debian's `lammps`: lmp) reads the last frame with
#   read_dump trajectory.dump STEP x y z vx vy vz box yes add keep
# and writes it back (write_dump, 17 digits). Its ids must be 1..n and its
# types tube + 1, its box the dump's box of that frame (along open axes the
# frame's bounding box: every centre -/+ R inside), its positions and
# velocities those of the dump exactly and those of trajectory.h5 to 1e-8
# relative (the dump has 10 significant digits). Exit 77 (skipped) where no
# LAMMPS binary is installed (scripts/test.sh installs it).
# usage: cli_lammps_dump.sh CNTDEM_BINARY
set -u
bin=$1
lmp=""
for c in lmp lmp_serial lmp_mpi; do
  if command -v "$c" >/dev/null 2>&1; then lmp=$(command -v "$c"); break; fi
done
[ -n "$lmp" ] || { echo "SKIP: no LAMMPS binary (lmp, lmp_serial, lmp_mpi) on PATH; Debian: apt-get install lammps"; exit 77; }
work=$(mktemp -d "${TMPDIR:-/tmp}/cntdem_cli_lammps.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cat > "$work/scene.toml" <<'TOML'
[scene]
name = "cli-lammps-dump"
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
direction = [1, 0.2, 0]
[box]
lo = ["-200 A", "-200 A", "-100 A"]
hi = ["200 A", "200 A", "100 A"]
periodic = ["z"]
[[stage]]
steps = 400
[output]
frame_every = 100
checkpoint = false
TOML
"$bin" run "$work/scene.toml" --backend serial --quiet --no-plots --out "$work/run" > "$work/run.log" 2>&1 ||
  { cat "$work/run.log"; fail "cntdem run"; }
[ -s "$work/run/trajectory.dump" ] || fail "no trajectory.dump"

# The LAMMPS input: boundary p where the dump says pp, f (fixed: the dump's
# box is kept as read) elsewhere; as many atom types as tubes.
/usr/bin/python3 - "$work" <<'PY' || fail "cannot write the LAMMPS input"
import sys
w = sys.argv[1]
lines = open(f"{w}/run/trajectory.dump").read().split("\n")
starts = [i for i, l in enumerate(lines) if l == "ITEM: TIMESTEP"]
s = starts[-1]
step = int(lines[s + 1])
n = int(lines[s + 3])
flags = lines[s + 4].split()[3:6]
ntypes = max(int(lines[s + 9 + i].split()[1]) for i in range(n))
bound = " ".join("p" if f == "pp" else "f" for f in flags)
open(f"{w}/in.read", "w").write(f"""units metal
atom_style atomic
boundary {bound}
region whole block 0 1 0 1 0 1
create_box {ntypes} whole
mass * 1.0
read_dump {w}/run/trajectory.dump {step} x y z vx vy vz box yes add keep
write_dump all custom {w}/lmp.dump id type xu yu zu vx vy vz modify sort id format float %.17g
""")
PY
(cd "$work" && "$lmp" -in in.read -log none -nocite > lmp.log 2>&1) || { cat "$work/lmp.log"; fail "LAMMPS could not read the dump"; }
grep -q "atoms added" "$work/lmp.log" || { cat "$work/lmp.log"; fail "LAMMPS added no atoms"; }

/usr/bin/python3 - "$work" <<'PY' || fail "LAMMPS read something else"
import sys
import h5py
import numpy as np
w = sys.argv[1]

def frames(path):
    """(step, box lo/hi (3x2), boundary flags, header, rows) of each frame."""
    lines = open(path).read().split("\n")
    out, i = [], 0
    while i < len(lines) and lines[i] == "ITEM: TIMESTEP":
        step, n = int(lines[i + 1]), int(lines[i + 3])
        flags = lines[i + 4].split()[3:6]
        box = np.array([[float(v) for v in lines[i + 5 + k].split()] for k in range(3)])
        head = lines[i + 8].split()[2:]
        rows = np.array([[float(v) for v in lines[i + 9 + j].split()] for j in range(n)])
        out.append((step, box, flags, head, rows))
        i += 9 + n
    return out

dump = frames(f"{w}/run/trajectory.dump")
step, box, flags, head, rows = dump[-1]
lstep, lbox, lflags, lhead, lrows = frames(f"{w}/lmp.dump")[-1]
col = {c: k for k, c in enumerate(head)}
lcol = {c: k for k, c in enumerate(lhead)}
n = len(rows)
bad = []
if len(dump) < 3: bad.append(f"only {len(dump)} frames")
if lstep != step: bad.append(f"LAMMPS step {lstep}, dump {step}")
if len(lrows) != n: bad.append(f"LAMMPS has {len(lrows)} atoms, the dump {n}")
if flags != ["ss", "ss", "pp"]: bad.append(f"dump boundary flags {flags}")
ids = lrows[:, lcol["id"]].astype(int)
if list(ids) != list(range(1, n + 1)): bad.append(f"LAMMPS ids {ids[:5]}..., not 1..{n}")
if not np.array_equal(rows[:, col["id"]].astype(int), np.arange(1, n + 1)): bad.append("dump ids not 1..n")

with h5py.File(f"{w}/run/trajectory.h5", "r") as f:
    t = f["particles/tubes"]
    hstep = int(t["position/step"][-1])
    hx = t["position/value"][-1]
    hv = t["velocity/value"][-1]
    species = t["species"][()] if "species" in t else None
    hid = t["id"][()] if "id" in t else None
if hstep != step: bad.append(f"trajectory.h5's last frame is step {hstep}, the dump's {step}")
if species is not None and not np.array_equal(lrows[:, lcol["type"]].astype(int), np.asarray(species).reshape(-1) + 1):
    bad.append("LAMMPS types are not tube + 1")
if hid is not None and not np.array_equal(np.asarray(hid).reshape(-1), np.arange(n)):
    bad.append("trajectory.h5's ids are no longer 0..n-1")

lx = lrows[:, [lcol["xu"], lcol["yu"], lcol["zu"]]]
lv = lrows[:, [lcol["vx"], lcol["vy"], lcol["vz"]]]
dx = rows[:, [col["x"], col["y"], col["z"]]]
dv = rows[:, [col["vx"], col["vy"], col["vz"]]]
r = rows[:, col["radius"]]

def rel(a, b):
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))

# LAMMPS holds what the dump says (write_dump's 17 digits round-trip)
if rel(lx, dx) > 1e-14: bad.append(f"LAMMPS positions differ from the dump's by {rel(lx, dx):.3g} relative")
if rel(lv, dv) > 1e-14: bad.append(f"LAMMPS velocities differ from the dump's by {rel(lv, dv):.3g} relative")
# and that is the run's state to the dump's 10 digits
ex, ev = rel(lx, hx), rel(lv, hv)
if ex > 1e-8: bad.append(f"LAMMPS positions differ from trajectory.h5's by {ex:.3g} relative")
if ev > 1e-8: bad.append(f"LAMMPS velocities differ from trajectory.h5's by {ev:.3g} relative")
# the box LAMMPS took is the dump's box of that frame, and holds every element
if np.max(np.abs(lbox - box)) > 1e-12 * np.max(np.abs(box)): bad.append(f"LAMMPS box {lbox.tolist()}, dump box {box.tolist()}")
for k in range(3):
    if flags[k] == "pp":
        continue
    lo, hi = box[k]
    if np.any(hx[:, k] - r < lo) or np.any(hx[:, k] + r > hi):
        bad.append(f"axis {'xyz'[k]}: an element (centre -/+ R) lies outside the box [{lo}, {hi}]")
    if not (np.isclose(lo, np.min(hx[:, k] - r), rtol=1e-12, atol=0) and np.isclose(hi, np.max(hx[:, k] + r), rtol=1e-12, atol=0)):
        bad.append(f"axis {'xyz'[k]}: box [{lo}, {hi}] is not the bounding box")
first_box = dump[0][1]
if np.array_equal(first_box[:2], box[:2]): bad.append("the box along the open axes did not follow the elements")
if np.any(first_box[2] != box[2]) or np.any(box[2] != [-100, 100]): bad.append(f"periodic box along z {box[2]}")
print(f"{n} atoms, step {step}: max |x_LAMMPS - x_h5| = {np.max(np.abs(lx - hx)):.3g} A ({ex:.3g} relative), "
      f"max |v_LAMMPS - v_h5| = {np.max(np.abs(lv - hv)):.3g} A/ps ({ev:.3g} relative)")
if bad:
    print("\n".join(bad))
    sys.exit(1)
PY
echo "LAMMPS: $(sed -n 's/^LAMMPS (\(.*\))$/\1/p' "$work/lmp.log" | head -n 1) ($lmp)"
echo "cli lammps dump: ok"
