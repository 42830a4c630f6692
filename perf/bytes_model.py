"""Bytes each kernel group must move through device memory per element-step
(double precision, every input read once and every output written once;
neighbour positions re-read through the cache are not counted).

Counts follow the Views each kernel touches (kernels/*.hpp). Symbols:
  b  = bonds per element (~1 for long tubes)
  m  = neighbour-list entries per element (full list, both directions)
  c  = vdW choices per element (nearest rule: ~ one per adjacent tube run)
On a GPU (gpu=True) the nearest rule's chooser also writes the factor h of each choice beside its
mark, and the gather reads it instead of evaluating the law again (kernels/vdw_nearest.hpp).
A kernel label that is not modelled here is reported as such, never guessed.
Each line of the table below gives the derivation of its count."""

D, I, L = 8, 4, 8  # bytes of a double, an int and a list offset (int64)


def per_element(label, b, m, c, gpu=False):
    """Bytes per element-step of the timer label, or None when not modelled."""
    model = {
        # f, t written
        "clear_forces": 6 * D,
        # per bond: ends 2I, stiffness 4D, bond memory (normal 3, fn 1, shear 3,
        # twist 1, bend 3 doubles) read + written, outputs f_j, m_j, x_c (9D) + energy D;
        # element x, v, omega read once per element (9D)
        "bonds::parallel_bond": 9 * D + b * (2 * I + 4 * D + 2 * 11 * D + 9 * D + D),
        # per element: x read, offsets 2I, incidence 2b ints, per bond end the
        # stored f_j, m_j, x_c read once per bond (9D per bond), f and t read + written
        "bonds::gather": 3 * D + 2 * I + 2 * b * I + b * 9 * D + 2 * 6 * D,
        # max |x - x_build|: two position arrays read
        "vdw::displacement_check": 2 * 3 * D,
        # x read once per element, offsets 2 int64, row of m neighbour ints and m pair-info ints,
        # a mark byte written per choice (in the chosen element's row; on a GPU its factor D too),
        # choice count I, own force 3D, energy D (neighbours' positions through the cache)
        "vdw::nearest_choose": 3 * D + 2 * L + 2 * m * I + c + (c * D if gpu else 0) + I + 3 * D + D,
        # x and own force read, offsets 2 int64, row of m mark bytes read and c cleared, a
        # neighbour int per mark, f read + written (the reaction's factor recomputed on a CPU,
        # read on a GPU)
        "vdw::nearest_gather": 3 * D + 3 * D + 2 * L + m + c + c * I + (c * D if gpu else 0) + 2 * 3 * D,
        # multi rule: x read, chain ends 2I, tube and index 2I, the 64-byte line record and the
        # link written (neighbours' positions through the cache)
        "vdw::multi_tangents": 3 * D + 4 * I + 64 + I,
        # own record 64 and tube_loop I, offsets 2 int64, row of m ints, f read + written, dE/dtau
        # written 3D, energy D, count I (neighbours' records through the cache)
        "vdw::multi_pairs": 64 + I + 2 * L + m * I + 2 * 3 * D + 3 * D + D + I,
        # link I, chain ends 2I, own dE/dtau 3D, f read + written (neighbours' dE/dtau through the cache)
        "vdw::multi_tangent_ends": 3 * I + 3 * D + 2 * 3 * D,
        # force, torque, mass, inertia, mask read; v, omega, x (3D each) and q (4D) read + written;
        # with a neighbour list, its build positions 3D read (the move checks the displacement there,
        # motion_watch.hpp)
        "integrate::leapfrog_damped": 6 * D + 2 * D + I + 2 * (9 * D + 4 * D) + 3 * D,
        "integrate::leapfrog": 6 * D + 2 * D + I + 2 * (9 * D + 4 * D) + 3 * D,
    }
    return model.get(label)


def parameters(rec):
    n = max(rec.get("elements", 1), 1)
    b = rec.get("bonds", 0) / n
    m = rec.get("neighbor_list", {}).get("pairs", 0) / n
    c = rec.get("vdw_choices_per_element", 4.0)
    return b, m, c


def bandwidth_table(rec, copy_bandwidth_gbs=None):
    """Per-kernel bytes/element-step, achieved GB/s and fraction of the copy
    bandwidth, plus totals for the modelled kernels."""
    b, m, c = parameters(rec)
    n, steps = rec["elements"], max(rec["steps"], 1)
    rows, tot_bytes, tot_time, unmodelled = [], 0.0, 0.0, []
    for label, k in rec.get("kernels", {}).items():
        per = per_element(label, b, m, c, gpu=rec.get("backend") == "cuda")
        if per is None:
            unmodelled.append(label)
            continue
        calls = max(k["calls"], 1)
        byts = per * n * calls
        gbs = byts / k["seconds"] / 1e9 if k["seconds"] > 0 else float("nan")
        rows.append({"kernel": label, "bytes_per_element_step": per, "achieved_GBps": gbs,
                     "fraction_of_copy": gbs / copy_bandwidth_gbs if copy_bandwidth_gbs else None})
        tot_bytes += byts
        tot_time += k["seconds"]
    total = {"bytes_per_element_step": tot_bytes / (n * steps),
             "achieved_GBps": tot_bytes / tot_time / 1e9 if tot_time > 0 else float("nan")}
    if copy_bandwidth_gbs:
        total["fraction_of_copy"] = total["achieved_GBps"] / copy_bandwidth_gbs
        # the floor: every modelled byte moved at the copy bandwidth
        total["floor_time_per_step_s"] = tot_bytes / steps / (copy_bandwidth_gbs * 1e9)
        total["measured_time_per_step_s"] = rec["kernel_time_s"] / steps
        total["fraction_of_floor"] = total["floor_time_per_step_s"] / total["measured_time_per_step_s"]
    return {"params": {"bonds_per_element": b, "neighbors_per_element": m, "choices_per_element": c},
            "kernels": rows, "total": total, "not_modelled": unmodelled}
