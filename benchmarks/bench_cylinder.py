"""Benchmark: a cylindrical fill and its cost per cell and step next to the 2-D silo's.

1. The cylindrical fill: stratification preset, r_w = 100 d, nr = 200, empty
   silo fed through the default spout (r_s = 2 d, R = d at its rim) until the
   surface has risen 50 d over the cone (:func:`fill_duration_cylindrical`);
   wall time, steps, cost per cell and step, and the mass balance.
2. The same cost measured for both models in this process on a heap, a fixed
   number of steps, nx = nr = 200 (medians of 5; compile time excluded), and
   the ratio cylinder / 2-D (target <= 1.3).  The cylinder uses the 2-D
   silo's reference stepping (explicit exchange, cfl 0.2); where the 2-D silo
   has several stepping modes (``stepping=``) both are measured.

Run:  python benchmarks/bench_cylinder.py  [--quick]
"""

import statistics
import sys
import time

import fipy_granular as fg
from fipy_granular.cylinder import CylindricalSilo, fill_duration_cylindrical


def cylinder_fill(rise=50.0):
    mix = fg.presets.stratification()
    m = CylindricalSilo(mix, 100.0, 200, 180.0, 360)
    t_end = fill_duration_cylindrical(mix, 100.0, rise, m.feed)
    t0 = time.perf_counter()
    m.advance(t_end)
    return time.perf_counter() - t0, m


def _silo_modes():
    """The 2-D silo's stepping modes, if it has several (``stepping=``); else the default."""
    import inspect
    if "stepping" in inspect.signature(fg.Silo).parameters:
        return ["reference", "fast"]
    return [None]


def per_cell_step(kind, n=200, steps=20000, stepping=None):
    mix = fg.presets.stratification()
    if kind == "silo":
        extra = {} if stepping is None else {"stepping": stepping}
        model = fg.Silo(mix, 100.0, n, 170.0, 170, feed=(0.5, 0.5), initial="heap", **extra)
    else:
        model = CylindricalSilo(mix, 100.0, n, 170.0, 170, initial="heap")
    model.advance(1e9, max_steps=10)  # warm up (compilation)
    t0 = time.perf_counter()
    model.advance(1e9, max_steps=steps)
    return (time.perf_counter() - t0) / (steps * n)


def main(quick=False):
    cylinder_fill(rise=1.0)  # compile
    wall, m = cylinder_fill(rise=10.0 if quick else 50.0)
    bal = max(abs(v["relative_residual"]) for v in m.mass_balance().values())
    print(f"cylindrical fill (stratification, r_w = 100 d, nr = 200, rise "
          f"{10 if quick else 50} d): {wall:.2f} s, {m.steps} steps, "
          f"{1e9 * wall / (m.steps * m.nr):.1f} ns per cell-step, mass residual {bal:.1e}")
    steps = 5000 if quick else 20000
    reps = 3 if quick else 5
    modes = _silo_modes()
    samples = {"cylinder": [], **{m: [] for m in modes}}
    for _ in range(reps):  # interleaved, so that a busy machine slows all alike
        samples["cylinder"].append(per_cell_step("cylinder", steps=steps))
        for mode in modes:
            samples[mode].append(per_cell_step("silo", steps=steps, stepping=mode))
    cyl = statistics.median(samples["cylinder"])
    print("model                          ns per cell-step (n = 200, heap, median)")
    print(f"cylindrical silo               {1e9 * cyl:8.1f}")
    for mode in modes:
        silo = statistics.median(samples[mode])
        name = "2-D silo" + ("" if mode is None else f" (stepping={mode})")
        print(f"{name:30s} {1e9 * silo:8.1f}   ratio cylinder / 2-D: {cyl / silo:.2f} "
              "(target <= 1.3)")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
