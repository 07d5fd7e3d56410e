"""Benchmark: the default stratification fill and the cost per cell and step.

1. The default run: stratification preset, L = 100 d, nx = 200, empty silo
   poured until the surface has risen 50 d over the full heap (target: under
   5 s).  Median of several runs, compile time excluded.
2. Cost per cell and step for nx = 100 ... 1600 (a fixed number of steps on
   a heap), and how it grows as nx doubles.
3. The FiPy formulation on the same problem, per step, and the ratio.

Run:  python benchmarks/bench_fill.py  [--quick]
"""

import statistics
import sys
import time

import fipy_granular as fg


def default_run():
    L = 100.0
    mix = fg.presets.stratification()
    silo = fg.Silo(mix, L, 200, 170.0, 340, feed=(0.5, 0.5))
    t0 = time.perf_counter()
    silo.advance(fg.fill_duration(mix, L, 50.0, silo.feed))
    return time.perf_counter() - t0, silo


def per_cell_step(nx, steps=20000, backend="numba"):
    silo = fg.Silo(fg.presets.stratification(), 100.0, nx, 170.0, 170, feed=(0.5, 0.5),
                   initial="heap", backend=backend)
    silo.advance(1e9, max_steps=10)  # warm up (compilation, FiPy setup)
    t0 = time.perf_counter()
    silo.advance(1e9, max_steps=steps)
    return (time.perf_counter() - t0) / (steps * nx)


def main(quick=False):
    default_run()  # compile
    runs = [default_run() for _ in range(2 if quick else 5)]
    times = [t for t, _ in runs]
    silo = runs[-1][1]
    print(f"default stratification run (L = 100 d, nx = 200, rise 50 d): median "
          f"{statistics.median(times):.2f} s over {len(times)} runs "
          f"({silo.steps} steps; min {min(times):.2f}, max {max(times):.2f})")
    print("nx     ns per cell-step   ratio to previous nx")
    previous = None
    for nx in (100, 200, 400, 800, 1600):
        reps = [per_cell_step(nx, steps=5000 if quick else 20000) for _ in range(3)]
        cost = statistics.median(reps)
        ratio = "" if previous is None else f"{cost / previous:.2f}"
        print(f"{nx:5d}  {1e9 * cost:10.1f}         {ratio}")
        previous = cost
    numba_cost = per_cell_step(200, steps=5000)
    fipy_cost = statistics.median([per_cell_step(200, steps=50, backend="fipy") for _ in range(3)])
    print(f"FiPy formulation at nx = 200: {1e3 * fipy_cost * 200:.1f} ms per step, "
          f"{fipy_cost / numba_cost:.0f} x the compiled loop ({1e6 * numba_cost * 200:.1f} us per step)")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
