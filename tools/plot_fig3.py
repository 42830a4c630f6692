#!/usr/bin/python3
"""Replica of the paper's Fig. 3(b): vdW energy vs normalised distance D for three tube radii,
Eq. (2) by numerical integration (solid) vs the approximate Eq. (1) (dashed), plus a panel with
the relative error of Eq. (1).

Usage: /usr/bin/python3 tools/plot_fig3.py fig3.csv fig3.png
The CSV comes from cntdem::write_fig3_csv (columns r,D,L,V_eq1,V_eq2,rel_err,V_eq2_segment,...).
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    data = np.genfromtxt(argv[1], delimiter=",", names=True)
    radii = np.unique(np.round(data["r"], 4))
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]

    fig, (ax, ex) = plt.subplots(2, 1, figsize=(6.4, 7.6), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 2]})
    depth = 0.0
    for r, c in zip(radii, colours):
        d = data[np.isclose(data["r"], r, atol=1e-3)]
        depth = min(depth, d["V_eq2"].min())
        ax.plot(d["D"], d["V_eq2"], ".-", color=c, lw=1.6, ms=3, label=f"r = {r:.2f} Å, Eq. (2) numerical")
        ax.plot(d["D"], d["V_eq1"], "--", color=c, lw=1.4, label=f"r = {r:.2f} Å, Eq. (1)")
        if "V_eq2_segment" in d.dtype.names:
            ax.plot(d["D"], d["V_eq2_segment"], ":", color=c, lw=1.0, alpha=0.7)
        # Relative error is meaningless where V crosses zero on the repulsive wall: mask there.
        d_min = d["D"][np.argmin(d["V_eq2"])]
        keep = (d["D"] >= d_min) | (np.abs(d["V_eq2"]) > 0.1 * np.abs(d["V_eq2"].min()))
        err = np.where(keep, 100.0 * d["rel_err"], np.nan)
        ex.plot(d["D"], err, "-", color=c, lw=1.6, label=f"r = {r:.2f} Å")
        if "err_over_depth" in d.dtype.names:
            ex.plot(d["D"], 100.0 * d["err_over_depth"], "--", color=c, lw=1.0, alpha=0.8)
    ax.plot([], [], "k:", lw=1.0, label="Eq. (2) with |x| ≤ T/2 as printed")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_ylim(1.25 * depth, -1.0 * depth)
    ax.set_xlim(0.2, 3.0)
    ax.set_ylabel("V (eV per element pair)")
    ax.set_title("Fig. 3(b) replica: vdW energy of parallel segments (T = 5.06 Å)", fontsize=10)
    ax.legend(fontsize=7, ncol=1, loc="lower right")

    ex.axhline(0.0, color="0.6", lw=0.6)
    ex.set_ylim(-30, 15)
    ex.set_xlabel("D = L/r − 2")
    ex.set_ylabel("Eq. (1) error (%)")
    ex.plot([], [], "k-", lw=1.6, label="(V₁ − V₂)/|V₂|  (masked near V₂ = 0)")
    ex.plot([], [], "k--", lw=1.0, label="(V₁ − V₂)/|min V₂|")
    ex.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(argv[2], dpi=130)


if __name__ == "__main__":
    main(sys.argv)
