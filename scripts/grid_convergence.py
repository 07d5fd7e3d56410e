"""The deposit's row height dy (and a coarse dx = dy) against the default grid (issue 18).

Runs the default stratifying fill of ``scripts/nx_convergence.py`` (its measurements: the
wavelength at x = 0.2 ... 0.8 L, the block |phi_1| difference) on grids given as
``dx/dy`` in grain sizes, stepped through the CLI's 40 frames (the measured rise rate),
one case at a time, and prints per case: nx, ny, dx, dy, steps, the wavelength (standard
error), the mean final surface height and the largest |h - h_finest| along the slope, the
measured rise rate, the mean block |phi_1| difference against the finest grid (the least
dx dy; blocks of ``--block`` d, default 4 so that rows of d/4 ... 2 d tile them), the
stepping seconds, the deposit's state arrays and the peak of the traced allocations::

    python scripts/grid_convergence.py [--length 375] [--rise 40] [--block 4]
        [--renewal mixed|stacked] [--repeat N] [dx/dy ...]

Default cases: ``0.5/0.25 0.5/0.5 0.5/1 0.5/2 1/1 2/2``.  The deposit's height is the
config's default (614 d at L = 375, rise 40), so ``ny = H / dy`` rows.

Why dy changes the dynamics at all (the surface flow reads only the surface layer):
``--divergence dx/dy_a dx/dy_b`` steps two runs in lockstep and prints the first step whose
surface h differs, and how often and how much the erosion branch of
:func:`fipy_granular.numerics.deposit.exchange_all` pulled from the stack (the only place
the rows enter a "mixed" run: the layer is refilled from the top cell, whose composition is
the mean of the rows' contents).
"""

import argparse
import math
import sys
import time
import tracemalloc
import warnings

import numpy as np

from fipy_granular.config.api import build, resolve
from nx_convergence import block_difference, one

CASES = ("0.5/0.25", "0.5/0.5", "0.5/1", "0.5/2", "1/1", "2/2")
#: the default grid (README, "The grid follows the width"): what "vs default" compares with
DEFAULT = (0.5, 0.5)


def grid(length, height, spec):
    """``(nx, ny)`` of a ``dx/dy`` spec (grain sizes): ``ceil(L / dx)``, ``ceil(H / dy)``."""
    dx, dy = (float(v) for v in spec.split("/"))
    return (int(math.ceil(round(length / dx, 9))), int(math.ceil(round(height / dy, 9))),
            (dx, dy))


def default_height(length, rise, keys):
    """The deposit height (grain sizes) the config gives this fill by default."""
    cfg = resolve({"silo": {"length": float(length), **keys},
                   "run": {"rise": float(rise), "vtk": False, "pictures": False}})
    return cfg["silo"]["height"]


def case(length, rise, height, spec, block, keys, repeat=1):
    """One grid, measured; run ``repeat`` times for the median stepping time (the results
    are the same bits each time)."""
    nx, ny, asked = grid(length, height, spec)
    tracemalloc.start()
    r = one(length, rise, nx, ny=ny, height=height, frames=40, block=block, silo_keys=keys)
    r["peak"] = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    walls = [r["wall"]] + [one(length, rise, nx, ny=ny, height=height, frames=40, block=block,
                               silo_keys=keys)["wall"] for _ in range(repeat - 1)]
    r["walls"], r["wall"] = walls, float(np.median(walls))
    r["asked"] = asked
    return r


def table(length, rise, specs, block, keys, repeat=1):
    height = default_height(length, rise, keys)
    with warnings.catch_warnings():  # compile first: the wall times are the stepping's
        warnings.simplefilter("ignore", RuntimeWarning)
        one(20.0, 20.0, 40, silo_keys=keys)
    rows = []
    for spec in specs:
        rows.append(case(length, rise, height, spec, block, keys, repeat))
        r = rows[-1]
        print(f"# done {spec}: nx {r['nx']} ny {r['ny']}, {r['steps']} steps, stepping "
              f"{', '.join(f'{w:.1f}' for w in r['walls'])} s", flush=True)
    fine = min(rows, key=lambda r: (r["dx"] * r["dy"], r["dx"]))
    base = next((r for r in rows if r["asked"] == DEFAULT), fine)
    print(f"\nL = {length:g} d, rise {rise:g} d, H = {height:g} d, blocks {block:g} d; "
          f"finest: nx {fine['nx']}, ny {fine['ny']}; 'vs default': dx = dy = d/2")
    print("| nx | ny | dx / d | dy / d | steps | wavelength / d (sem) | vs default | pairs "
          "at L/2 | swing | mean h / d | max abs(h - h_finest) / d | rise rate (expected) | "
          "phi_1 vs finest | t gamma | stepping s | deposit MB | peak traced MB |")
    print("|" + "---|" * 17)
    for r in rows:
        hf = np.interp(r["x"], fine["x"], fine["h"])
        rr = r["metrics"]["rise_rate"]
        print(f"| {r['nx']} | {r['ny']} | {r['dx']:.4g} | {r['dy']:.4g} | {r['steps']} | "
              f"{r['mean_wave']:.2f} ({r['sem_wave']:.2f}) | "
              f"{100 * (r['mean_wave'] / base['mean_wave'] - 1):+.1f}% | {r['count']} | "
              f"{r['swing']:.3f} | {np.mean(r['h']):.4f} | {np.max(np.abs(r['h'] - hf)):.3g} | "
              f"{rr['measured']:.6f} ({rr['expected']:.6f}) | "
              f"{block_difference(r['blocks'], fine['blocks']):.4f} | {r['metrics']['t']:.6g} | "
              f"{r['wall']:.1f} | "
              f"{r['deposit_bytes'] / 1e6:.1f} | {r['peak'] / 1e6:.0f} |", flush=True)


def divergence(length, rise, spec_a, spec_b, keys):
    """Step two grids in lockstep: the first step whose h differs, and the stack's pulls."""
    height = default_height(length, rise, keys)
    runs = []
    for spec in (spec_a, spec_b):
        nx, ny, _ = grid(length, height, spec)
        cfg = resolve({"silo": {"length": float(length), "nx": nx, "ny": ny,
                                "height": float(height), **keys},
                       "run": {"rise": float(rise), "vtk": False, "pictures": False}})
        silo, p = build(cfg)
        runs.append(silo)
    a, b = runs
    if a.nx != b.nx:
        raise SystemExit("--divergence: the two grids need the same dx")
    until, first, pulls, steps_pulling, volume, k = p["until"], None, 0, 0, 0.0, 0
    while a.t < until or b.t < until:
        before = a.deposit.colvol.copy()
        a.advance(until, max_steps=1)  # (a finished run takes no step)
        b.advance(until, max_steps=1)
        k += 1
        pulled = np.nonzero(a.deposit.colvol < before)[0]
        if pulled.size:
            pulls += pulled.size
            steps_pulling += 1
            volume += float(np.sum(before[pulled] - a.deposit.colvol[pulled]))
            if pulls == pulled.size:
                print(f"first pull from the stack: step {k}, t = {a.t:.6g}, columns "
                      f"{pulled.min()}-{pulled.max()}, largest {np.max(before[pulled] - a.deposit.colvol[pulled]):.3g} d^2")
        if first is None and not np.array_equal(a.h, b.h):
            i = int(np.argmax(np.abs(a.h - b.h)))
            first = k
            print(f"first difference of h: step {k}, t = {a.t:.6g}, column {i} "
                  f"(x = {a.deposit.x[i]:.4g} d), |dh| = {abs(a.h[i] - b.h[i]):.3g} d, "
                  f"phi_1 seen {a.phi1[i]:.12f} / {b.phi1[i]:.12f}; pulls before it: "
                  f"{pulls}", flush=True)
    print(f"steps {a.steps} / {b.steps}; the stack was pulled from in {steps_pulling} steps "
          f"({pulls} column-steps, {volume:.4g} d^2 in all, against "
          f"{sum(a._poured()):.4g} d^2 poured); final max |h_a - h_b| = "
          f"{np.max(np.abs(a.h - b.h)):.3g} d")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cases", nargs="*", default=list(CASES), help="dx/dy in grain sizes")
    ap.add_argument("--length", type=float, default=375.0)
    ap.add_argument("--rise", type=float, default=40.0)
    ap.add_argument("--block", type=float, default=4.0)
    ap.add_argument("--renewal", choices=("mixed", "stacked"), default=None)
    ap.add_argument("--divergence", nargs=2, metavar="DX/DY")
    ap.add_argument("--repeat", type=int, default=1, help="runs per case (median stepping s)")
    a = ap.parse_args(argv)
    keys = {} if a.renewal is None else {"surface_renewal": a.renewal}
    if a.divergence:
        return divergence(a.length, a.rise, *a.divergence, keys)
    t0 = time.perf_counter()
    table(a.length, a.rise, a.cases, a.block, keys, max(1, a.repeat))
    print(f"# {time.perf_counter() - t0:.0f} s in all")


if __name__ == "__main__":
    main(sys.argv[1:])
