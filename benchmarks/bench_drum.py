"""Benchmark: the drum's two steppings, and their cost per surface cell and step beside the silo's.

1. 5 rotations (``--quick``: 1) of a drum of radius 50 d at the default resolution with
   each stepping: complete-segregation preset, fill 1/2, uniform start, the defaults of
   :class:`fipy_granular.geometries.drum.model.Drum` (omega = 0.002 gamma, n = 2 R = 100
   surface cells of about 1 d, a polar bed of 50 x 314 cells).  Wall time (compilation
   excluded), steps, cost per surface cell and step, the conservation residual, the
   segregation reached.  ``--fine``: the same at n = 4 R (cells of d/2).
2. The cost per surface cell and step of the drum (both steppings, from the state after
   one rotation) and of the 2-D silo's fast stepping (its default; a heap, nx = 200, as
   ``benchmarks/bench_cylinder.py``), a fixed number of steps each, compilation
   excluded, interleaved, medians of 5 (3 with ``--quick``): the ratio drum fast / silo
   (target <= 1.5).  ``--before PATH``: also the drum's reference stepping of the code at
   PATH (an older checkout: its ``fipy_granular`` imported in a subprocess), in the same
   sitting.

Run:  python benchmarks/bench_drum.py  [--quick] [--fine] [--before PATH]
"""

import os
import statistics
import subprocess
import sys
import time

import fipy_granular as fg
from fipy_granular.geometries.drum.measure import mean_phi1
from fipy_granular.geometries.drum.model import Drum

MODES = ("reference", "fast")


def full_run(rotations, stepping, n=None):
    mix = fg.presets.complete_segregation()
    Drum(mix, 10.0, n=40, stepping=stepping).advance(10.0)  # compile
    d = Drum(mix, 50.0, fill=0.5, n=n, stepping=stepping)
    t0 = time.perf_counter()
    d.run(rotations=rotations)
    wall = time.perf_counter() - t0
    res = max(abs(v["relative_residual"]) for v in d.mass_balance().values())
    print(f"drum R = 50 d, n = {d.n}, polar bed {d.n_rho} x {d.n_phi}, omega = {d.omega:g}, "
          f"{stepping:9s}: {rotations} rotations in {wall:6.2f} s, {d.steps:7d} steps (mean dt "
          f"{d.t / d.steps:.4f}), {1e9 * wall / (d.steps * d.n):4.0f} ns per surface cell and "
          f"step; mass residual {res:.1e}, segregation index {d.segregation_index():.3f}, "
          f"core - rim phi1 {mean_phi1(d, 0, 20.0) - mean_phi1(d, 40.0):.3f}, voids "
          f"{d.voids():.1e}")


_DRUMS = {}


def per_cell_step(kind, stepping="fast", steps=20000):
    """Wall seconds per surface cell and step of ``steps`` steps (compilation excluded)."""
    if kind == "silo":
        model = fg.Silo(fg.presets.stratification(), 100.0, 200, 170.0, 170, feed=(0.5, 0.5),
                        initial="heap", stepping=stepping)
        model.advance(1e9, max_steps=10)
        cells = 200
    else:
        if stepping not in _DRUMS:
            kw = {} if stepping == "reference" else {"stepping": stepping}
            d = Drum(fg.presets.complete_segregation(), 50.0, **kw)  # a --before code has
            d.advance(d.period)  # no stepping keyword: its only stepping is the reference
            _DRUMS[stepping] = d
        model = _DRUMS[stepping].copy()
        cells = model.n
    t0 = time.perf_counter()
    model.advance(1e9, max_steps=steps)
    return (time.perf_counter() - t0) / (steps * cells)


def before_sample(path, steps):
    """:func:`per_cell_step` of the drum's reference stepping of the code at ``path``."""
    env = {**os.environ, "PYTHONPATH": os.path.abspath(path)}
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--sample", str(steps)],
                         env=env, cwd=os.path.abspath(path), check=True, capture_output=True,
                         text=True)
    return float(out.stdout.split()[-1])


def main(quick=False, fine=False, before=None):
    rotations = 1 if quick else 5
    for stepping in MODES:
        full_run(rotations, stepping)
        if fine:
            full_run(rotations, stepping, n=200)
    steps = 5000 if quick else 20000
    reps = 3 if quick else 5
    keys = [("silo", "fast"), ("drum", "reference"), ("drum", "fast")]
    samples = {k: [] for k in keys + ([("before", "reference")] if before else [])}
    for _ in range(reps):  # interleaved, so that a busy machine slows all alike
        for kind, stepping in keys:
            samples[(kind, stepping)].append(per_cell_step(kind, stepping, steps))
        if before:
            samples[("before", "reference")].append(before_sample(before, steps))
    med = {k: 1e9 * statistics.median(v) for k, v in samples.items()}
    print(f"ns per surface cell and step (median of {reps}, {steps} steps each):")
    if before:
        print(f"  drum, reference stepping, before ({before}): {med[('before', 'reference')]:6.1f}")
    print(f"  drum, reference stepping:                {med[('drum', 'reference')]:6.1f}")
    print(f"  drum, fast stepping:                     {med[('drum', 'fast')]:6.1f}")
    print(f"  2-D silo, fast stepping (nx = 200, heap): {med[('silo', 'fast')]:6.1f}")
    print(f"  drum fast / silo fast: {med[('drum', 'fast')] / med[('silo', 'fast')]:.2f} "
          "(target <= 1.5)")


if __name__ == "__main__":
    if "--sample" in sys.argv:  # one sample for --before (run with the older code's path)
        per_cell_step("drum", "reference", int(sys.argv[sys.argv.index("--sample") + 1]))
        print(per_cell_step("drum", "reference",
                            int(sys.argv[sys.argv.index("--sample") + 1])))
    else:
        main(quick="--quick" in sys.argv, fine="--fine" in sys.argv,
             before=sys.argv[sys.argv.index("--before") + 1] if "--before" in sys.argv
             else None)
