"""Benchmark: a laboratory cell, L = 1000 d, nx = 1000, rise 300 d, J = 1 v d (target: < 60 s).

The stratification preset poured into an empty silo 1000 grains wide until
the surface has risen 300 d over the full heap
(:func:`fipy_granular.fill_duration`, about 7e5 / gamma), with the default
``stepping="fast"``.  The deposit keeps 2 rows per grain of a cross-section
just above the fill (``ny`` is the cost of memory, not of steps).  Prints the
wall time (median of ``--repeat`` runs, compile time excluded), the steps,
the mean step, the cost per cell and step, the layer count and the mass
balance; ``--reference`` also times the explicit stepping on the first
``--reference-time`` of simulated time and extrapolates it.

Run:  python benchmarks/bench_lab.py [--repeat N] [--reference]
"""

import argparse
import math
import statistics
import time

import fipy_granular as fg

L, NX, RISE, J = 1000.0, 1000, 300.0, 1.0


def lab_silo(stepping="fast"):
    mix = fg.presets.stratification()
    t11, t22, _, _ = mix.angles
    height = math.tan(0.5 * (t11 + t22)) * L + RISE + 100.0  # heap + rise + margin
    ny = int(2 * height)  # 2 rows per grain
    return fg.Silo(mix, L, NX, height, ny, feed=(0.5 * J, 0.5 * J), stepping=stepping), mix


def run(stepping="fast", until=None):
    silo, mix = lab_silo(stepping)
    duration = fg.fill_duration(mix, L, RISE, silo.feed) if until is None else until
    t0 = time.perf_counter()
    silo.advance(duration)
    return time.perf_counter() - t0, silo


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--reference", action="store_true")
    ap.add_argument("--reference-time", type=float, default=5000.0)
    args = ap.parse_args()
    fg.Silo(fg.presets.stratification(), 10.0, 10, 20.0, 10).advance(1.0)  # compile
    runs = [run() for _ in range(args.repeat)]
    wall = statistics.median(t for t, _ in runs)
    silo = runs[-1][1]
    mb = silo.mass_balance()
    res = max(abs(v["relative_residual"]) for v in mb.values())
    lm = fg.analysis.layer_measurement(silo)
    print(f"lab cell L = {L:g} d, nx = {NX}, ny = {silo.ny}, rise {RISE:g} d, J = {J:g} v d, "
          f"t = {silo.t:.0f}/gamma, stepping = fast: median {wall:.1f} s over {len(runs)} "
          f"run(s) (target < 60 s)")
    print(f"  {silo.steps} steps, mean dt {silo.t / silo.steps:.3f}, "
          f"{1e9 * wall / (silo.steps * NX):.1f} ns per cell-step, "
          f"{lm['count']} layer pairs at x = L/2 (wavelength {lm['wavelength']:.1f} d), "
          f"mass residual {res:.1e}")
    if args.reference:
        t_ref, ref = run("reference", until=args.reference_time)
        est = t_ref * silo.t / args.reference_time
        print(f"  reference stepping: {ref.steps} steps to t = {args.reference_time:g} in "
              f"{t_ref:.1f} s ({1e9 * t_ref / (ref.steps * NX):.1f} ns per cell-step); "
              f"whole fill about {est:.0f} s")


if __name__ == "__main__":
    main()
