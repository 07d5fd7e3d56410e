"""Benchmark: the size and cost of a frame of output, today's writer against the lab options.

Two silos, stratification preset, J = 1 v d:

- the default fill (L = 100 d, nx = 200, ny = 340), poured until the
  surface has risen 50 d (:func:`fipy_granular.fill_duration`);
- the laboratory cell of issue 11 (L = 1000 d, nx = 1000, height 1300 d,
  ny = 1300), poured half of the time it takes to rise 300 d (a deposit
  about half full: the size of a frame depends on its arrays, and a frame
  half full is the mean of a run's frames).

For each writer it prints the bytes of one frame (deposit and surface, or
the HDF5 frame file), the seconds to build and write it (median of
``--repeat``), and the 40 frames of a lab run projected from it (mesh file
included once).  ``--series`` also runs the whole lab fill (rise 300 d)
writing 40 frames (and t = 0) with today's writer, the lab VTK options and
the XDMF series, and prints the measured sizes and write times.

Run:  python benchmarks/bench_output.py [--repeat N] [--series] [--cache FILE]
"""

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import fipy_granular as fg
from fipy_granular.geometries.silo.output import DepositXDMF, silo_datasets
from fipy_granular.io.xdmf import GZIP_LEVEL
from fipy_granular.io.vtk import VTKSeries

LAB = dict(length=1000.0, nx=1000, height=1300.0, ny=1300)
FRAMES = 40

WRITERS = [  # (label, format, options)
    ("VTK today: float64, 7 arrays, zlib 5", "vtk", dict()),
    ("VTK float32, 7 arrays, zlib 5", "vtk", dict(precision="float32")),
    ("VTK float32, lab arrays, zlib 5", "vtk", dict(precision="float32", fields="lab")),
    ("VTK float32, lab arrays, zlib 1", "vtk", dict(precision="float32", fields="lab", level=1)),
    ("VTK float32, lab arrays, zlib 9", "vtk", dict(precision="float32", fields="lab", level=9)),
    ("VTK float32, lab arrays, lz4", "vtk", dict(precision="float32", fields="lab",
                                                compressor="lz4")),
    ("VTK float32, lab arrays, lzma", "vtk", dict(precision="float32", fields="lab",
                                                 compressor="lzma")),
    ("VTK float64, lab arrays, zlib 5", "vtk", dict(fields="lab")),
    (f"XDMF float64, 7 arrays, gzip {GZIP_LEVEL}", "xdmf", dict(precision="float64", fields=None)),
    (f"XDMF float64, lab arrays, gzip {GZIP_LEVEL}", "xdmf", dict(precision="float64", fields="lab")),
    (f"XDMF float32, lab arrays, gzip {GZIP_LEVEL}", "xdmf", dict(precision="float32", fields="lab")),
]


def default_silo():
    mix = fg.presets.stratification()
    silo = fg.Silo(mix, 100.0, 200, 170.0, 340, feed=(0.5, 0.5))
    silo.advance(fg.fill_duration(mix, 100.0, 50.0, silo.feed))
    return silo


def lab_silo(cache=None):
    mix = fg.presets.stratification()
    silo = fg.Silo(mix, LAB["length"], LAB["nx"], LAB["height"], LAB["ny"], feed=(0.5, 0.5))
    if cache is not None and Path(cache).exists():
        with np.load(cache) as f:
            silo.restore({k: f[k] for k in f.files})
        return silo
    t0 = time.perf_counter()
    silo.advance(0.5 * fg.fill_duration(mix, LAB["length"], 300.0, silo.feed))
    print(f"lab cell filled half way to t = {silo.t:.4g} in {time.perf_counter() - t0:.1f} s")
    if cache is not None:
        np.savez(cache, **silo.state())
    return silo


def vtk_writer(directory, precision="float64", fields=None, compressor="zlib", level=None):
    """``write(silo)`` of a VTK series: the silo's arrays (precision, fields), the series'
    compression."""
    series = VTKSeries(directory, compressor=compressor, level=level)
    return lambda silo: series.write_datasets(silo.t, silo_datasets(silo, precision, fields))


def xdmf_writer(directory, **options):
    """``write(silo)`` of the deposit's XDMF series."""
    return DepositXDMF(directory, **options).write


def frame_bytes(directory):
    """Bytes of the frame files in ``directory`` (the collections not counted)."""
    return sum(p.stat().st_size for p in Path(directory).iterdir()
               if p.is_file() and not p.name.endswith(".pvd"))


def measure(silo, fmt, options, repeat):
    """(bytes of one frame, bytes written once (mesh), seconds per frame)."""
    times, size, once = [], 0, 0
    for _ in range(repeat):
        with tempfile.TemporaryDirectory(dir=os.environ.get("TMPDIR")) as tmp:
            if fmt == "vtk":
                write = vtk_writer(tmp, **options)
                t0 = time.perf_counter()
                write(silo)
                times.append(time.perf_counter() - t0)
            else:
                write = xdmf_writer(tmp, **options)
                write(silo)  # the first write also writes the mesh
                once = (Path(tmp) / "deposit_mesh.h5").stat().st_size
                t0 = time.perf_counter()
                write(silo)  # a frame as a run writes it (mesh already there)
                times.append(time.perf_counter() - t0)
            if fmt == "xdmf":
                size = (Path(tmp) / "deposit_00000.h5").stat().st_size
            else:
                size = frame_bytes(tmp)
    return size, once, statistics.median(times)


def report(name, silo, repeat, project):
    print(f"\n{name}: nx = {silo.nx}, ny = {silo.ny}, {silo.nx * silo.ny} cells, "
          f"t = {silo.t:.4g}")
    head = f"  {'writer':40s} {'MB/frame':>9s} {'s/frame':>8s}"
    print(head + (f" {'MB/40 frames':>13s}" if project else ""))
    for label, fmt, options in WRITERS:
        size, once, sec = measure(silo, fmt, options, repeat)
        line = f"  {label:40s} {size / 1e6:9.2f} {sec:8.3f}"
        if project:
            line += f" {(FRAMES * size + once) / 1e6:13.1f}"
        print(line + (f"   (mesh file {once / 1e6:.2f} MB, once)" if once else ""))


SERIES = [  # (label, make the writer of a frame, write(silo), in a directory)
    ("VTK today: float64, 7 arrays, zlib 5", lambda d: vtk_writer(d)),
    ("VTK float32, lab arrays, zlib 5", lambda d: vtk_writer(d, precision="float32",
                                                             fields="lab")),
    (f"XDMF float32, lab arrays, gzip {GZIP_LEVEL}", lambda d: xdmf_writer(d)),
]


def series_run():
    """The whole lab fill with 40 frames (and t = 0) in each writer: measured sizes and times."""
    mix = fg.presets.stratification()
    silo = fg.Silo(mix, LAB["length"], LAB["nx"], LAB["height"], LAB["ny"], feed=(0.5, 0.5))
    until = fg.fill_duration(mix, LAB["length"], 300.0, silo.feed)
    with tempfile.TemporaryDirectory(dir=os.environ.get("TMPDIR")) as tmp:
        writers = [(label, make(Path(tmp) / str(i)), [])
                   for i, (label, make) in enumerate(SERIES)]
        for k in range(FRAMES + 1):
            silo.advance(until * k / FRAMES)
            for _, write, seconds in writers:
                t0 = time.perf_counter()
                write(silo)
                seconds.append(time.perf_counter() - t0)
        print(f"\nlab fill (rise 300 d, t = {until:.4g}), {FRAMES} frames and t = 0, measured:")
        print(f"  {'writer':40s} {'MB in all':>10s} {'s writing':>10s} {'s/frame':>8s}")
        for i, (label, _, seconds) in enumerate(writers):
            total = sum(p.stat().st_size for p in (Path(tmp) / str(i)).iterdir())
            print(f"  {label:40s} {total / 1e6:10.1f} {sum(seconds):10.1f} "
                  f"{statistics.median(seconds):8.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--series", action="store_true")
    ap.add_argument("--cache", default=None, help="npz of the half-full lab state (reused)")
    args = ap.parse_args()
    report("default fill", default_silo(), args.repeat, project=False)
    report("lab cell, half full", lab_silo(args.cache), args.repeat, project=True)
    if args.series:
        series_run()


if __name__ == "__main__":
    main()
