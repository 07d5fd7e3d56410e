"""Benchmark: how long a run takes to stop when asked (issue 18: "within a second").

``fipy-granular run CONFIG -o DIR --overwrite`` is started, SIGINT (or SIGTERM) is sent
at a moment spread over ``[--after, --after + --span]`` seconds, and the time from the
signal to the process's exit is printed (each sample, then the median and the largest),
with the exit status (130 expected) and the checkpoint's size.  Where the signal lands -
in the stepping, a frame, a periodic checkpoint - is chance: the spread of the samples
is the figure.

The default config is the plain laboratory cell at the default grid (``[silo] length =
1000``, nothing else: 2000 x 3640 cells, a 175 MB checkpoint, 7.3 M-cell XDMF frames):
the largest a user gets from a one-line config.

Run:  python benchmarks/bench_stop.py [--samples N] [--after S] [--span S] [--term]
      [--config FILE]

The machine's load average is printed before and after: a stop on a shared machine is
slower (the checkpoint's write dominates; README, "Runs stop when asked").
"""

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CONFIG = """[silo]
length = 1000.0

[feed]
J1 = 0.5
J2 = 0.5

[run]
rise = 300.0
"""


def load():
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def sample(cfg, out, wait, signum):
    """Start the run, signal it after ``wait`` s; ``(seconds to exit, status, tail)``."""
    proc = subprocess.Popen([sys.executable, "-m", "fipy_granular", "run", str(cfg), "-o",
                             str(out), "--overwrite", "--quiet"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    time.sleep(wait)
    if proc.poll() is not None:
        return None, proc.returncode, proc.stdout.read()[-300:]
    t0 = time.perf_counter()
    proc.send_signal(signum)
    text, _ = proc.communicate()
    return time.perf_counter() - t0, proc.returncode, text.strip().splitlines()[-1:]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=5)
    ap.add_argument("--after", type=float, default=20.0,
                    help="seconds after the start of the first signal (past start-up)")
    ap.add_argument("--span", type=float, default=15.0)
    ap.add_argument("--term", action="store_true", help="SIGTERM instead of SIGINT")
    ap.add_argument("--config", type=Path, default=None)
    args = ap.parse_args()
    signum = signal.SIGTERM if args.term else signal.SIGINT
    print(f"before: {load()} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cfg = args.config or tmp / "lab.toml"
        if args.config is None:
            cfg.write_text(CONFIG)
        times = []
        for k in range(args.samples):
            wait = args.after + args.span * k / max(1, args.samples - 1)
            dt, status, tail = sample(cfg, tmp / "out", wait, signum)
            size = (tmp / "out" / "checkpoint.npz").stat().st_size / 1e6 \
                if (tmp / "out" / "checkpoint.npz").exists() else 0.0
            if dt is None:
                print(f"  signal at {wait:.1f} s: the run had already ended (status {status})")
                continue
            times.append(dt)
            print(f"  signal at {wait:5.1f} s: exit {status} after {dt:.2f} s "
                  f"(checkpoint {size:.0f} MB) {tail}")
    if times:
        print(f"{signal.Signals(signum).name} to exit: median {statistics.median(times):.2f} s, "
              f"largest {max(times):.2f} s over {len(times)} samples (target 1 s)")
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
