"""The convergence table behind the default ``silo.nx`` (README, "Grid"; docs/model.md 6.x).

Runs the default stratifying fill (the config's defaults but ``silo.length``,
``silo.nx`` and ``run.rise``) at several cell sizes dx/d for each width and
prints the layer wavelength, the layer count and swing at x = L/2, the
segregation front's width the mean rolling thickness R at the end, and against the finest grid the
relative change of the wavelength and the mean difference of phi_1 over the
deposit in 5 d x 5 d blocks (:func:`blocks`):

    python scripts/nx_convergence.py [L:rise:nx,nx,... ...]
    python scripts/nx_convergence.py --cylinder r_w:rise:nr,nr,...

Default: ``100:50:25,50,100,200,400 375:40:125,200,250,375,750,1500``; the README's
table adds ``100:50:200,400,800,1600`` and ``375:40:3000`` (13 minutes on a busy machine)
and the cylinder's ``--cylinder 100:30:50,100,200,400``.  The row height dy (and dx = dy)
is varied by ``scripts/grid_convergence.py``, with these measurements (:func:`one`,
:func:`wavelengths`, :func:`blocks`, :func:`block_difference`).
"""

import sys
import time
import warnings

import numpy as np

from fipy_granular.config.api import build, resolve
from fipy_granular.analysis import layer_measurement
from fipy_granular.geometries.silo.measure import run_metrics
from fipy_granular.run.controller import frame_times

#: the columns (fractions of L) the wavelength is averaged over
XS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)

CASES = ("100:50:25,50,100,200,400", "375:40:125,200,250,375,750,1500")
#: the blocks (grain sizes, x and y) the deposit's composition is compared over
BLOCK = 5.0


def blocks(silo, size=BLOCK):
    """phi_1 of the deposit in ``size`` x ``size`` blocks (grain sizes; volume-weighted; NaN
    where a block is less than half full): a grid-independent picture of the layers."""
    dep, d = silo.deposit, silo.mixture.grain_size
    xc = (np.arange(dep.nx) + 0.5) * dep.dx / d
    yc = (np.arange(dep.ny) + 0.5) * dep.dy / d
    bx = np.minimum((xc // size).astype(int), int(silo.length / d // size) - 1)
    by = (yc // size).astype(int)
    nbx, nby = bx.max() + 1, by.max() + 1
    v1 = np.zeros((nby, nbx))
    v2 = np.zeros((nby, nbx))
    cap = np.zeros((nby, nbx))
    np.add.at(v1, (by[:, None], bx[None, :]), dep.volume1)
    np.add.at(v2, (by[:, None], bx[None, :]), dep.volume2)
    np.add.at(cap, (by[:, None], bx[None, :]), np.full(dep.volume1.shape, dep.dx * dep.dy))
    full = (v1 + v2) > 0.5 * cap
    return np.where(full, v1 / np.where(full, v1 + v2, 1.0), np.nan)


def wavelengths(silo):
    """The wavelength / d averaged over the columns x = XS L and its standard error: one
    column's five or so pairs quantise it (to the rows, dy) and the layers' phase moves with
    the grid.  (mean, sem, the columns' values)."""
    waves = [layer_measurement(silo, x=f * silo.length)["wavelength"] for f in XS]
    waves = np.array([w for w in waves if w is not None and np.isfinite(w)]) / \
        silo.mixture.grain_size
    sem = float(np.std(waves, ddof=1) / np.sqrt(len(waves))) if waves.size > 1 else float("nan")
    return (float(np.mean(waves)) if waves.size else float("nan")), sem, waves


def block_difference(b, fine):
    """The mean |phi_1| difference of two :func:`blocks` pictures over the blocks both fill."""
    n = tuple(min(a, c) for a, c in zip(b.shape, fine.shape))
    both = np.isfinite(b[:n[0], :n[1]]) & np.isfinite(fine[:n[0], :n[1]])
    return float(np.mean(np.abs(b[:n[0], :n[1]] - fine[:n[0], :n[1]])[both]))


def one(L, rise, nx, ny=None, height=None, frames=None, block=BLOCK, silo_keys=None):
    """The default stratifying fill of width L, rise ``rise`` (grain sizes) on ``nx`` columns
    (and ``ny`` rows of a deposit ``height`` high: default the config's, 2 rows per grain),
    measured.  ``frames``: stepped through the CLI's ``run.frames`` equal parts (the mean h of
    each frame gives the measured rise rate); None: one advance (the nx table's runs)."""
    s = {"length": float(L), "nx": int(nx), **(silo_keys or {})}
    if ny is not None:
        s.update(ny=int(ny), height=float(height))
    cfg = resolve({"silo": s, "run": {"rise": float(rise), "vtk": False, "pictures": False}})
    silo, p = build(cfg)
    means = [(silo.t, float(np.mean(silo.h)))]
    t0 = time.perf_counter()
    if frames is None:
        silo.advance(p["until"])
    else:
        for t in frame_times(p["until"], frames=frames)[1:]:
            silo.advance(t)
            means.append((silo.t, float(np.mean(silo.h))))
    wall = time.perf_counter() - t0
    m = run_metrics(silo, means if frames is not None else ())
    mean_wave, sem_wave, _ = wavelengths(silo)
    d = silo.mixture.grain_size
    R = float(np.mean(silo.R1 + silo.R2)) / d
    return dict(blocks=blocks(silo, block), mean_wave=mean_wave, sem_wave=sem_wave, L=L, nx=nx,
                dx=L / nx, wavelength=m["layers"]["wavelength"],
                count=m["layers"]["count"], swing=m["layers"]["swing"],
                front=m["segregation_front"]["width"], R=R, wall=wall, metrics=m,
                steps=silo.steps, h=silo.h / d, x=silo.deposit.x / d, ny=silo.deposit.ny,
                dy=silo.deposit.dy / d, deposit_bytes=deposit_bytes(silo.deposit))


def deposit_bytes(dep):
    """Bytes of a deposit's state arrays: the (ny, nx) books and the per-column arrays (the
    frames' views, :meth:`~fipy_granular.numerics.deposit.Deposit.fields`, come on top)."""
    cells = sum(a.nbytes for a in (dep.vol1, dep.vol2, dep.tsum, dep.cap))
    return cells + sum(a.nbytes for a in (dep.colvol, dep.top, dep.layer1, dep.layer2,
                                           dep.layert))


def one_cylinder(radius, rise, nr):
    """The cylinder's default fill (a spout of 2 d) with ``nr`` rings: the wavelength at
    r = 0.5 ... 0.9 r_w, where the layers form (README, the cylinder's table)."""
    from fipy_granular.geometries.cylinder.measure import layer_measurement as ring_layers
    cfg = resolve({"cylinder": {"radius": float(radius), "nr": int(nr)},
                   "run": {"rise": float(rise), "vtk": False, "pictures": False}})
    model, p = build(cfg)
    t0 = time.perf_counter()
    model.advance(p["until"])
    wall = time.perf_counter() - t0
    lays = [ring_layers(model, f * model.radius) for f in RS]
    waves = np.array([lay["wavelength"] for lay in lays
                      if lay["wavelength"] is not None and np.isfinite(lay["wavelength"])])
    waves = waves / model.mixture.grain_size
    return dict(L=radius, nx=nr, dx=(radius - 2.0) / nr, wall=wall,
                mean_wave=float(np.mean(waves)) if waves.size else float("nan"),
                sem_wave=float(np.std(waves, ddof=1) / np.sqrt(waves.size))
                if waves.size > 1 else float("nan"),
                pairs=[lay["count"] for lay in lays])


#: the radii (fractions of r_w) of the cylinder's wavelength
RS = (0.5, 0.6, 0.7, 0.8, 0.9)


def main_cylinder(cases):
    print("| r_w / d | nr | dr / d | wavelength / d at 0.5-0.9 r_w (sem) | vs finest | pairs "
          "at 0.5 ... 0.9 r_w | wall s |")
    print("|---|---|---|---|---|---|---|")
    for case in cases:
        radius, rise, nrs = case.split(":")
        rows = [one_cylinder(float(radius), float(rise), int(n)) for n in nrs.split(",")]
        ref = rows[-1]["mean_wave"]
        for r in rows:
            print(f"| {r['L']:g} | {r['nx']} | {r['dx']:.3g} | {r['mean_wave']:.2f} "
                  f"({r['sem_wave']:.2f}) | {100 * (r['mean_wave'] / ref - 1):+.1f}% | "
                  f"{', '.join(map(str, r['pairs']))} | {r['wall']:.1f} |", flush=True)


def main(argv):
    if argv and argv[0] == "--cylinder":
        return main_cylinder(argv[1:])
    cases = argv or CASES
    with warnings.catch_warnings():  # compile first: the wall times are the stepping's
        warnings.simplefilter("ignore", RuntimeWarning)  # (a fill too small for layers)
        one(20.0, 20.0, 40)
    print("| L / d | nx | dx / d | wavelength / d at L/2 | at 0.2-0.8 L (sem) | vs finest | pairs | swing | phi_1 vs finest "
          "| front width / d | mean R / d | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for case in cases:
        L, rise, nxs = case.split(":")
        rows = [one(float(L), float(rise), int(n)) for n in nxs.split(",")]
        ref = rows[-1]["mean_wave"]
        fine = rows[-1]["blocks"]
        for r in rows:
            dphi = block_difference(r["blocks"], fine)
            rel = r["mean_wave"] / ref - 1
            wl = r["wavelength"] if r["wavelength"] is not None else float("nan")
            fr = r["front"] if r["front"] is not None else float("nan")
            print(f"| {r['L']:g} | {r['nx']} | {r['dx']:.3g} | {wl:.3f} | {r['mean_wave']:.2f} ({r['sem_wave']:.2f}) | {100 * rel:+.1f}% | "
                  f"{r['count']} | {r['swing']:.3f} | {dphi:.3f} | {fr:.3g} | {r['R']:.4f} | "
                  f"{r['wall']:.1f} |", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
