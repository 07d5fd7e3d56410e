"""ParaView time series of a silo run.

Each frame writes ``deposit_NNNNN.vti`` (the cross-section: cell arrays
``phi1, phi2, fill, t_laid, volume1, volume2, floor``; ``floor`` is the
fraction of a cell below the silo floor, and ``fill`` is NaN inside it)
and ``surface_NNNNN.vtp`` (a line along the static surface with point arrays
``h, R1, R2, theta, phi1``), then rewrites ``deposit.pvd`` and
``surface.pvd``.  Every file is written under a temporary name and renamed,
so a run that dies leaves a series ParaView opens.
"""

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

__all__ = ["VTKSeries", "read_pvd", "atomic_write_text"]


def atomic_write_text(path, text):
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _pvd_text(frames):
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for t, name in frames:
        lines.append(f'    <DataSet timestep="{t!r}" group="" part="0" file="{name}"/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    return "\n".join(lines)


def read_pvd(path):
    """The ``(time, file name)`` pairs of a ``.pvd`` collection."""
    root = ET.parse(path).getroot()
    return [(float(ds.get("timestep")), ds.get("file")) for ds in root.iter("DataSet")]


class VTKSeries:
    """Frames of a silo run in ``directory`` (created if needed).

    Opening a directory that already holds a series continues it; frames
    later than the silo's time are dropped at the next write (a run resumed
    from an earlier checkpoint).
    """

    def __init__(self, directory):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.frames = []
        pvd = self.directory / "deposit.pvd"
        if pvd.exists():
            self.frames = [t for t, _ in read_pvd(pvd)]

    def write(self, silo):
        """Write the current state of ``silo`` as the next frame."""
        import pyvista as pv
        self.frames = [t for t in self.frames if t < silo.t]
        k = len(self.frames)
        dep = silo.deposit
        grid = pv.ImageData(dimensions=(dep.nx + 1, dep.ny + 1, 1), spacing=(dep.dx, dep.dy, 1.0),
                            origin=(0.0, 0.0, 0.0))
        for name, arr in dep.fields().items():
            grid.cell_data[name] = np.ascontiguousarray(arr).ravel()  # x fastest, row 0 = floor
        grid.field_data["time"] = np.array([silo.t])
        pts = np.column_stack([silo.x, silo.h, np.zeros(silo.nx)])
        line = pv.lines_from_points(pts)
        for name in ("h", "R1", "R2", "theta", "phi1"):
            line.point_data[name] = np.asarray(getattr(silo, name), dtype=float)
        line.field_data["time"] = np.array([silo.t])
        names = {}
        for stem, data, ext in (("deposit", grid, "vti"), ("surface", line, "vtp")):
            name = f"{stem}_{k:05d}.{ext}"
            tmp = self.directory / f".tmp_{name}"
            data.save(tmp)
            os.replace(tmp, self.directory / name)
            names[stem] = name
        self.frames.append(silo.t)
        for stem, ext in (("deposit", "vti"), ("surface", "vtp")):
            atomic_write_text(self.directory / f"{stem}.pvd",
                              _pvd_text([(t, f"{stem}_{i:05d}.{ext}")
                                         for i, t in enumerate(self.frames)]))
        return names
