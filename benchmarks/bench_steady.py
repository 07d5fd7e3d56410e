"""Benchmark: a 1000-point steady profile (target: under 50 ms); prints medians.

Run:  python benchmarks/bench_steady.py
"""

import statistics
import time

import fipy_granular as fg


def main(repeats=15):
    out = {}
    for name in ("case_b", "case_c", "complete_segregation"):
        mix = getattr(fg.presets, name)()
        for exact in (True, False):
            fg.steady_fill(mix, 100.0, 0.5, exact=exact, points=1000)  # warm up
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                fg.steady_fill(mix, 100.0, 0.5, exact=exact, points=1000)
                times.append(time.perf_counter() - t0)
            out[(name, exact)] = statistics.median(times)
            print(f"{name:22s} {'exact' if exact else 'leading':8s} median {1e3 * out[(name, exact)]:6.1f} ms "
                  f"(min {1e3 * min(times):.1f}, max {1e3 * max(times):.1f}) over {repeats} runs")
    return out


if __name__ == "__main__":
    main()
