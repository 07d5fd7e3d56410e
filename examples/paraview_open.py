"""Open a run's output with ParaView's own readers and check it against the package's reader.

Two steps, because ParaView's Python (``pvpython``) is not the package's:

1. ``pvpython examples/paraview_open.py OUT/deposit.xdmf dump.npz`` reads every
   frame with each of ParaView's readers of the file (XDMF: ``Xdmf3ReaderS``,
   ``Xdmf3ReaderT`` and the XDMF2 ``XDMFReader``; ``.pvd``: ``PVDReader``;
   a single dataset such as ``silo3d.vtu``: the reader ParaView picks)
   and saves the times and the cell and point arrays.
2. ``python examples/paraview_open.py --compare dump.npz OUT/deposit.xdmf``
   reads the same series with the package (:func:`fipy_granular.io.xdmf.read_series`,
   or pyvista for ``.pvd``) and prints, per reader, whether the times and
   every array agree bit for bit (NaN where NaN).  Exit status 1 if not.

Checked with ParaView 5.11.0 (Debian 12's ``paraview`` package): all readers
agree bit for bit with meshio and pyvista: the deposit of a run with
``run.output = "xdmf"``, the ``.pvd`` series of the silo, the cylinder and
the drum, and the cylinder's ``silo3d.vtu``.
"""

import sys


def dump(path, target):
    """pvpython side: every frame of ``path`` through each ParaView reader, into ``target``."""
    import numpy as np
    import paraview.simple as pvs
    from vtk.numpy_interface import dataset_adapter as dsa

    readers = (["Xdmf3ReaderS", "Xdmf3ReaderT", "XDMFReader"] if path.endswith(".xdmf")
               else ["PVDReader"] if path.endswith(".pvd") else ["OpenDataFile"])
    arrays = {}
    for name in readers:
        ctor = getattr(pvs, name)
        reader = (ctor(FileNames=[path]) if name == "XDMFReader" else
                  ctor(path) if name == "OpenDataFile" else ctor(FileName=path))
        algo = reader.GetClientSideObject()
        times = [float(t) for t in reader.TimestepValues] or [0.0]  # one file: one frame
        arrays[f"{name}/times"] = np.array(times)
        for k, t in enumerate(times):
            algo.UpdateTimeStep(t)
            data = algo.GetOutputDataObject(0)
            if data.IsA("vtkMultiBlockDataSet"):
                data = data.GetBlock(0)
            wrapped = dsa.WrapDataObject(data)
            for kind, fields in (("cell", wrapped.CellData), ("point", wrapped.PointData)):
                for field in fields.keys():  # copies: the reader reuses its buffers
                    arrays[f"{name}/{k}/{kind}:{field}"] = np.array(fields[field], copy=True)
        print(f"{name}: {len(times)} frames")
    np.savez(target, **arrays)


def compare(target, path):
    """Package side: the dump against the package's own reading; True if all agree."""
    import numpy as np
    if path.endswith(".xdmf"):
        from fipy_granular.io.xdmf import read_series
        frames = [(t, {f"cell:{f}": a for f, a in data.items()})
                  for t, data in read_series(path)[2]]
    elif not path.endswith(".pvd"):  # one dataset: one frame
        import pyvista as pv
        block = pv.read(path)
        frames = [(0.0, {**{f"cell:{f}": block.cell_data[f] for f in block.cell_data},
                         **{f"point:{f}": block.point_data[f] for f in block.point_data}})]
    else:
        import pyvista as pv
        reader = pv.get_reader(path)
        frames = []
        for k, t in enumerate(reader.time_values):
            reader.set_active_time_value(t)
            block = reader.read()[0]
            frames.append((t, {**{f"cell:{f}": block.cell_data[f] for f in block.cell_data},
                               **{f"point:{f}": block.point_data[f] for f in block.point_data}}))
    got = np.load(target)
    names = sorted({key.split("/")[0] for key in got.files})
    ok = True
    for name in names:
        times = got[f"{name}/times"]
        same = len(times) == len(frames) and all(a == b for a, b in
                                                  zip(times, (t for t, _ in frames)))
        bad = []
        for k, (_, want) in enumerate(frames):
            for field, value in want.items():
                key = f"{name}/{k}/{field}"
                if key not in got.files or not np.array_equal(
                        got[key].ravel(), np.asarray(value).ravel(), equal_nan=True):
                    bad.append(f"frame {k} {field}")
        print(f"{name}: {len(times)} frames, times {'equal' if same else 'DIFFER'}, "
              f"{sum(len(w) for _, w in frames)} arrays: "
              + ("all equal bit for bit" if not bad else f"differ: {', '.join(bad[:5])}"))
        ok = ok and same and not bad
    return ok


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--compare":
        sys.exit(0 if compare(sys.argv[2], sys.argv[3]) else 1)
    if len(sys.argv) == 3:
        dump(sys.argv[1], sys.argv[2])
        sys.exit(0)
    sys.exit(__doc__)
