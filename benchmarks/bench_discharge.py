"""Benchmark: the discharge of the laboratory cell's fill, through the command line (issue 17).

The fill is the plain lab config of issue 18 (benchmarks/bench_lab.py: ``[silo] length =
1000.0, nx = 1000``, ``[feed] J1 = J2 = 0.5``, ``[run] rise = 300.0``), run once through
``fipy-granular run`` and kept in a cache directory (``--cache``; or give a finished fill
with ``--fill``).  Then, each through the command line in a fresh process (medians of
``--repeat`` runs, printed with every run's figure):

1. the whole discharge of a small fill (the tests' silo 40 d wide, 20 d of rise:
   ``fipy-granular discharge SMALL -o OUT``, all defaults): wall time and stepping time;
2. the lab fill's discharge for ``--duration`` (1/gamma; a config ``[discharge] fill = LAB``,
   ``[run] duration, frames = 1`` run by ``fipy-granular run``): wall time, stepping time,
   milliseconds a step, and the rest (reading the fill, the kinematic field, two frames of
   the ParaView series, the picture, the checkpoint);
3. the projection of the whole lab discharge (the default ``fraction = 0.99``, 40 frames):
   its step count from the config's estimate (the model's own step rule) times the
   measured time a step, and at most 20.5 times the window's rest for 41 frames.  An upper
   bound: the time a step falls as the silo empties (the loops visit only the rows
   holding grains).

``--full`` runs the whole lab discharge through ``fipy-granular discharge LAB -o OUT`` as
well (hours, see below).  ``--before ROOT`` runs the same with another checkout of the
package (e.g. ``git worktree add /tmp/before <commit>``) interleaved with this one, for a
before/after from one sitting.  The first run of each checkout compiles the kernels (an
untimed warm-up run).  The machine's load is printed before and after: on a shared
machine the numbers are upper bounds.

Run:  python benchmarks/bench_discharge.py [--repeat N] [--duration T] [--before ROOT]
      [--fill DIR] [--cache DIR] [--full]

Measured here (2 cores, load average 5 to 7; ``--before`` the code before this benchmark's
commit, ``--repeat 2 --duration 5``), two sittings: the lab discharge's step with the surface
flow 1656 -> 514 and 857 -> 233 ms, the small fill's 1.13 -> 0.31 and 0.68 -> 0.18 ms; the lab
window's wall 116 -> 39 s (its kinematic field 30-45 s -> 1.3 s).  The whole lab discharge
(349,000 steps) stays 14-23 h of stepping: far from the minute asked (docs/model.md, section
5.4, "Cost").
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

LAB = """[silo]
length = 1000.0
nx = 1000

[feed]
J1 = 0.5
J2 = 0.5

[run]
rise = 300.0
frames = 40
"""

SMALL = """[silo]
length = 40.0
nx = 80

[run]
rise = 20.0
frames = 4
vtk = false
pictures = false
"""

TARGET = 60.0


def load():
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def cli(args, root, cwd_out=None):
    """``python -m fipy_granular ARGS`` with the package of checkout ``root``; wall time."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "fipy_granular", *args], capture_output=True,
                          text=True, cwd=root)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"{' '.join(args)} failed ({proc.returncode}): {proc.stderr.strip()[-600:]}")
    return wall


def finished(run_dir):
    return (Path(run_dir) / "metrics.json").is_file()


def fill(cache, name, text):
    """A finished fill of config ``text`` in ``cache/name`` (run once, then reused)."""
    out = Path(cache) / name
    if not finished(out):
        cfg = Path(cache) / f"{name}.toml"
        cfg.write_text(text)
        print(f"running the {name} (once, kept in {out}) ...", flush=True)
        wall = cli(["run", str(cfg), "-o", str(out), "--overwrite", "--quiet"], ROOT)
        print(f"  {name}: {wall:.1f} s")
    return out


def metrics(out):
    return json.loads((Path(out) / "metrics.json").read_text())


def small_discharge(root, small, work, tag):
    out = Path(work) / f"small-{tag}"
    wall = cli(["discharge", str(small), "-o", str(out), "--overwrite", "--quiet"], root)
    m = metrics(out)
    return dict(wall=wall, stepping=m["wall_time_s"], steps=m["steps"])


def lab_window(root, lab, work, tag, duration):
    cfg = Path(work) / f"window-{tag}.toml"
    cfg.write_text(f'[discharge]\nfill = "{lab}"\n\n[run]\nduration = {duration!r}\n'
                   "frames = 1\n")
    out = Path(work) / f"window-{tag}"
    wall = cli(["run", str(cfg), "-o", str(out), "--overwrite", "--quiet"], root)
    m = metrics(out)
    return dict(wall=wall, stepping=m["wall_time_s"], steps=m["steps"])


def full_steps(root, lab):
    """The whole lab discharge's step count: the config's estimate (the model's rule)."""
    code = ("import json, sys; from fipy_granular.config.api import resolve, estimate; "
            f"print(estimate(resolve({{'discharge': {{'fill': {str(lab)!r}}}}}))['steps'])")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=root)
    if proc.returncode != 0:
        sys.exit(f"the estimate failed: {proc.stderr.strip()[-400:]}")
    return int(proc.stdout.split()[-1])


def med(runs, key):
    return statistics.median(r[key] for r in runs)


def show(label, runs):
    walls = ", ".join(format(r["wall"], ".1f") for r in runs)
    step = med(runs, "stepping")
    per = step / max(statistics.median(r["steps"] for r in runs), 1)
    print(f"  {label}: wall {med(runs, 'wall'):.1f} s, stepping {step:.2f} s "
          f"({statistics.median(r['steps'] for r in runs):.0f} steps, {1e3 * per:.2f} ms a "
          f"step), rest {med(runs, 'wall') - step:.1f} s; median of {len(runs)} ({walls} s)")
    return per


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--duration", type=float, default=10.0,
                    help="1/gamma of the lab discharge timed (default 10: about 130 steps)")
    ap.add_argument("--before", help="another checkout of the package, run alongside")
    ap.add_argument("--fill", help="a finished lab fill to discharge (default: the cache's)")
    ap.add_argument("--cache", default=os.path.join(tempfile.gettempdir(),
                                                    f"fipy_granular_bench-{os.getuid()}"))
    ap.add_argument("--full", action="store_true", help="also the whole lab discharge (hours)")
    args = ap.parse_args()
    print(f"before: {load()} on {os.cpu_count()} cores")
    os.makedirs(args.cache, mode=0o700, exist_ok=True)
    lab = Path(args.fill).resolve() if args.fill else fill(args.cache, "lab-fill", LAB)
    small = fill(args.cache, "small-fill", SMALL)
    roots = {"after": ROOT}
    if args.before:
        roots = {"before": Path(args.before).resolve(), **roots}
    with tempfile.TemporaryDirectory() as work:
        for tag, root in roots.items():  # compile (or load) the kernels, untimed
            small_discharge(root, small, work, tag)
        res = {tag: dict(small=[], window=[]) for tag in roots}
        for _ in range(args.repeat):
            for tag, root in roots.items():
                res[tag]["small"].append(small_discharge(root, small, work, tag))
                res[tag]["window"].append(lab_window(root, lab, work, tag, args.duration))
        steps = full_steps(ROOT, lab)
        for tag in roots:
            print(f"{tag} ({roots[tag]}):")
            show("small fill, whole discharge (fipy-granular discharge)", res[tag]["small"])
            per = show(f"lab fill, discharge for {args.duration:g}/gamma (fipy-granular run)",
                       res[tag]["window"])
            rest = med(res[tag]["window"], "wall") - med(res[tag]["window"], "stepping")
            total = steps * per + 20.5 * rest  # 41 frames against the window's 2
            print(f"  lab fill, whole discharge projected: {steps:,} steps x {1e3 * per:.1f} "
                  f"ms = {steps * per / 3600:.1f} h of stepping, at most {total / 3600:.1f} h "
                  f"with 41 frames (target < {TARGET:g} s)")
        if args.full:
            t0 = time.perf_counter()
            cli(["discharge", str(lab), "-o", str(Path(work) / "full"), "--overwrite",
                 "--quiet"], ROOT)
            print(f"lab fill, whole discharge (fipy-granular discharge): wall "
                  f"{time.perf_counter() - t0:.1f} s (target < {TARGET:g} s)")
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
