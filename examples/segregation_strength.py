"""Segregation strength against size difference (case A) and roughness difference (case B).

Steady filling, leading order, equal feed, L = 100 d.  Strength is measured
two ways: the exponent eta = xi_12 / x_2(theta_22) of the power law at the
bottom (eq. fit), and the spread of the static composition along the slope,
phi_1(L) - phi_1(0.05 L).

- Case A (size only): pure angles 40 degrees, cross angles 40 -+ delta, and
  ``Delta x_12 = -delta / 150`` gamma per degree (the larger grains set the
  smaller rolling more easily as the size difference grows).
- Case B (surface only): theta_rr - theta_mm from 1 to 12 degrees around
  46, ``x(theta_rm) = 0.375 gamma`` as in the paper.

Run:  python -m examples.segregation_strength  [OUTPUT_DIR]
"""

import csv
import sys
from pathlib import Path

import numpy as np

import fipy_granular as fg

HERE = Path(__file__).resolve().parent


def _strength(mix):
    p = fg.steady_fill(mix, 100.0, 0.5, x=np.array([5.0, 100.0]), exact=False)
    return fg.power_law_exponent(mix), float(p.phi1[1] - p.phi1[0])


def run(output=HERE / "figures"):
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    rows = []
    for delta in (0.5, 1.0, 2.0, 3.0, 4.0, 6.0):
        mix = fg.presets.case_a(theta12=40.0 + delta, theta21=40.0 - delta, dx12=-delta / 150)
        eta, spread = _strength(mix)
        rows.append(dict(case="A", difference_deg=delta, eta=eta, spread=spread))
    for diff in (1.0, 2.0, 4.0, 6.0, 9.0, 12.0):
        t11, t22 = 46.0 + diff / 2, 46.0 - diff / 2
        x0 = 0.375 + 0.5 * np.radians(t11 - 46.0)
        mix = fg.presets.case_b(theta11=t11, theta22=t22, x0=x0)
        eta, spread = _strength(mix)
        rows.append(dict(case="B", difference_deg=diff, eta=eta, spread=spread))
    with open(output / "segregation_strength.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for case, label, marker in (("A", "case A: cross-angle difference theta_sl - theta_ss",
                                 "o-"), ("B", "case B: theta_rr - theta_mm", "s-")):
        pts = [r for r in rows if r["case"] == case]
        axes[0].plot([r["difference_deg"] for r in pts], [r["eta"] for r in pts], marker,
                     label=label)
        axes[1].plot([r["difference_deg"] for r in pts], [r["spread"] for r in pts], marker)
    axes[0].set_ylabel(r"$\eta$ (power law at the wall)")
    axes[1].set_ylabel(r"$\phi_1(L) - \phi_1(0.05 L)$")
    for ax in axes:
        ax.set_xlabel("difference (degrees)")
    axes[0].legend(fontsize=7)
    fig.suptitle("segregation strength, steady filling (leading order)", fontsize=10)
    fig.tight_layout()
    fig.savefig(output / "segregation_strength.png", dpi=100)
    plt.close(fig)
    return rows


if __name__ == "__main__":
    for row in run(*sys.argv[1:]):
        print(row)
