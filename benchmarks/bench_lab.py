"""Benchmark: the laboratory cell from a plain config, through the command line (issue 18).

The config, exactly (nothing else; every other key its default)::

    [silo]
    length = 1000.0
    nx = 1000
    [feed]
    J1 = 0.5
    J2 = 0.5
    [run]
    rise = 300.0
    frames = 40

1. ``python -m fipy_granular run CONFIG -o DIR --quiet`` (``--repeat`` runs, medians):
   the wall time of the whole job (target < 30 s), the disk it leaves (target < 300 MB;
   also by file type) and its stepping time (``metrics.json``'s ``wall_time_s``).
2. ``--split``: the job once more in this process, its wall time split into stepping,
   frames, pictures (and the other final files), checkpoints and the rest.

The machine's load (``os.getloadavg``) is printed before and after: on a shared machine
the numbers are upper bounds.

Run:  python benchmarks/bench_lab.py [--repeat N] [--split] [--keep DIR]

Measured here, old code (960be63) and new back to back at load average about 2: the job
98.5 s then 74.2 s, stepping 63.3 s then 48.5 s (81 then 62 ns per cell and step); new
first, 72.4 s against 81.2 s (stepping 44.9 s against 52.6 s); 251 MB (README, "The
laboratory cell, issue 18").  The CPU time of the job is printed too: on a
shared machine it is the figure the others' load inflates least.  (A parallel settling of
the columns on 2 threads was measured 30 times slower than one thread's loop under load and
taken out: README, "One core".)  2026-12-17, load average about 1: 65.6 s (stepping 45.4 s,
frames 13.4 s in the split), 258.8 MB; 75.0 s the same morning before gzip level 1 and the
frames' fewer arrays.
"""

import argparse
import collections
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's package, for the parts run in this process

CONFIG = """[silo]
length = 1000.0
nx = 1000

[feed]
J1 = 0.5
J2 = 0.5

[run]
rise = 300.0
frames = 40
"""

WALL_TARGET, DISK_TARGET = 30.0, 300e6
NX = 1000  # the config's silo.nx: the surface cells a step updates


def load():
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def disk(out):
    """Bytes under ``out``, and by file type."""
    kinds = collections.Counter()
    for p in out.rglob("*"):
        if p.is_file():
            kinds[p.suffix or p.name] += p.stat().st_size
    return sum(kinds.values()), kinds


def cli_run(work, tag="run"):
    """One run of the plain config: wall, disk, metrics."""
    cfg = work / f"{tag}.toml"
    cfg.write_text(CONFIG)
    out = work / f"{tag}-out"
    t0 = time.perf_counter()
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run([sys.executable, "-m", "fipy_granular", "run", str(cfg), "-o",
                           str(out), "--overwrite", "--quiet"], capture_output=True, text=True,
                          cwd=ROOT)  # this checkout's package
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    if proc.returncode != 0:
        sys.exit(f"the run failed ({proc.returncode}): {proc.stderr.strip()[-400:]}")
    total, kinds = disk(out)
    metrics = json.loads((out / "metrics.json").read_text())
    return dict(wall=wall, cpu=cpu, disk=total, kinds=kinds, stepping=metrics["wall_time_s"],
                steps=metrics["steps"])


def report(label, runs):
    wall = statistics.median(r["wall"] for r in runs)
    step = statistics.median(r["stepping"] for r in runs)
    size = runs[-1]["disk"]
    steps = runs[-1]["steps"]
    ns = statistics.median(r["stepping"] / (r["steps"] * NX) * 1e9 for r in runs)
    print(f"{label}: wall {wall:.1f} s (target < {WALL_TARGET:g} s), stepping {step:.1f} s "
          f"({steps:,} steps of {NX} cells, {ns:.1f} ns per cell and step), "
          f"disk {size / 1e6:.1f} MB (target < {DISK_TARGET / 1e6:g} MB); median of "
          f"{len(runs)} run(s), walls {', '.join(format(r['wall'], '.1f') for r in runs)} s")
    print(f"  CPU time of the job (user + system; what a shared machine's load inflates least): "
          f"{statistics.median(r['cpu'] for r in runs):.1f} s")
    print("  disk by type: " + ", ".join(f"{k} {v / 1e6:.1f} MB" for k, v in
                                         runs[-1]["kinds"].most_common()))
    return wall, step


def split(work):
    """The job in this process, its wall time split by phase."""
    import fipy_granular.io.vtk as vtk
    import fipy_granular.run.job as job
    from fipy_granular.config.api import load as load_cfg
    from fipy_granular.geometries.silo import output
    spent = collections.Counter()

    def timed(owner, name, key):
        fn = getattr(owner, name)

        def wrapper(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                spent[key] += time.perf_counter() - t0
        setattr(owner, name, wrapper)
    timed(job, "save_checkpoint", "checkpoints")
    timed(job, "_draw", "pictures")
    timed(vtk.VTKSeries, "write_datasets", "frames")
    timed(output.DepositXDMF, "write", "frames")
    cfg_path = work / "split.toml"
    cfg_path.write_text(CONFIG)
    t0 = time.perf_counter()
    result = job.run_job(load_cfg(cfg_path), output=work / "split-out", overwrite=True,
                         quiet=True)
    wall = time.perf_counter() - t0
    spent["stepping"] = result["wall_time_s"]
    rest = wall - sum(spent.values())
    print(f"split of one job in-process: wall {wall:.1f} s = " + ", ".join(
        f"{k} {spent[k]:.1f} s" for k in ("stepping", "frames", "pictures", "checkpoints"))
        + f", rest (start-up, compile or cache load, metrics) {rest:.1f} s")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--split", action="store_true")
    ap.add_argument("--keep", help="keep the outputs in this directory")
    args = ap.parse_args()
    print(f"before: {load()} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(args.keep or tmp)
        work.mkdir(parents=True, exist_ok=True)
        runs = [cli_run(work) for _ in range(args.repeat)]
        report("plain lab config, defaults", runs)
        if args.split:
            split(work)
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
