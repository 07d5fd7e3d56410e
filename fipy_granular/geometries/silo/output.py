"""What a 2-D silo writes for ParaView: the deposit and the surface line, VTK or XDMF.

A frame is ``deposit`` (an ``ImageData`` of the cross-section, cell arrays
``phi1, phi2, fill, t_laid, volume1, volume2, floor``; ``floor`` is the
fraction of a cell below the silo floor, ``fill`` is NaN inside it) and
``surface`` (a line along the static surface, point arrays ``h, R1, R2,
theta, phi1``, and the flow law's per-cell states when it has them: ``P1``
with a ``percolation_speed``, ``flowing`` with a ``start_angle``;
:func:`~fipy_granular.io.vtk.surface_line`), written by
:class:`~fipy_granular.io.vtk.VTKSeries`.  With
``run.output = "xdmf"`` the deposit goes to one XDMF + HDF5 series
(:class:`~fipy_granular.io.xdmf.XDMFSeries`, :class:`DepositXDMF`) and the
surface line stays VTK.

Output at lab scale: ``silo_datasets(silo, precision="float32", fields="lab")``
writes only ``phi1, fill, t_laid`` in float32 (``phi2 = 1 - phi1`` is
redundant, ``floor`` constant, the volumes are in the checkpoint, exact), a
quarter of the full frame after compression.  The functions' defaults write
all seven arrays in float64.

A configured run's defaults follow the size (:func:`frame_defaults`): up to
:data:`LARGE_FRAME_CELLS` deposit cells, VTK with all seven arrays in float64
(as always); past it, XDMF + HDF5 (gzip with the shuffle filter) of the lab
fields in float32.  :func:`frame_dtypes` is the one definition of what a frame
holds: the writer casts to it and the dry run's disk estimate
(:func:`frame_bytes`) sums it; the surface line's arrays are
:func:`~fipy_granular.io.vtk.surface_arrays` of the law's states, for the writer
and for :func:`frame_bytes` alike.
"""

import numpy as np

from ...errors import ParameterError, quote
from ...io.vtk import surface_line, surface_line_bytes

__all__ = ["silo_datasets", "surface_dataset", "deposit_arrays", "check_fields", "silo_mesh",
           "DepositXDMF", "frame_writers", "frame_defaults", "frame_dtypes", "frame_bytes",
           "SILO_FIELDS", "LAB_FIELDS", "PRECISIONS", "LARGE_FRAME_CELLS"]

#: the cell arrays of a deposit frame, in the order they are written
SILO_FIELDS = ("phi1", "phi2", "fill", "t_laid", "volume1", "volume2", "floor")

#: the arrays a large run needs for viewing: ``phi2 = 1 - phi1`` is redundant,
#: ``volume1, volume2`` are in the checkpoint (exact), ``floor`` is constant and
#: ``fill`` is NaN where the floor is (docs/model.md, "Output")
LAB_FIELDS = ("phi1", "fill", "t_laid")

#: the arrays meant only for viewing: written in the requested precision
VIEW_FIELDS = frozenset({"phi1", "phi2", "fill", "t_laid", "floor"})

PRECISIONS = ("float64", "float32")

#: past this many deposit cells (nx ny) a configured run's frames default to XDMF + HDF5 of
#: the lab fields in float32 (:func:`frame_defaults`): at 250,000 cells a frame of all seven
#: float64 arrays is 14 MB before compression, 41 frames more than half a GB
LARGE_FRAME_CELLS = 250_000

#: an allowance for the headers of a frame's files (XML, HDF5 metadata)
_HEADER_BYTES = 16384


def frame_defaults(nx, ny):
    """``(output, precision, fields)`` of a configured run's frames by default, by its size.

    Up to :data:`LARGE_FRAME_CELLS` deposit cells: ``("vtk", "float64", "all")`` (the
    frames as always); past it ``("xdmf", "float32", "lab")``: one XDMF + HDF5 series of
    ``phi1, fill, t_laid`` in float32 (the checkpoint stays exact; docs/model.md, "Output").
    """
    if int(nx) * int(ny) > LARGE_FRAME_CELLS:
        return "xdmf", "float32", "lab"
    return "vtk", "float64", "all"


def frame_dtypes(precision="float64", fields=None):
    """``{name: numpy dtype}`` of a deposit frame's cell arrays, in :data:`SILO_FIELDS` order.

    The one definition of what a frame holds: :func:`deposit_arrays` (the writer) casts to
    it and :func:`frame_bytes` (the dry run's estimate) sums it.  Arrays of
    :data:`VIEW_FIELDS` take ``precision``; ``volume1, volume2`` stay float64.
    """
    precision, fields = check_fields(precision, fields)
    return {name: np.dtype(precision if name in VIEW_FIELDS else "float64")
            for name in SILO_FIELDS if name in fields}


def frame_bytes(nx, ny, run, mesh=True, states=()):
    """Bytes of one frame of a run, before compression: an upper bound of what it writes.

    ``run`` is a resolved ``[run]`` (``output``, ``precision``, ``fields``), ``states``
    the flow law's per-cell states (``FlowLaw.cell_states``, or
    ``config.flow.cell_state_names`` of a config).  The deposit's cell arrays
    (:func:`frame_dtypes`, ``nx ny`` values each), the surface line
    (:func:`~fipy_granular.io.vtk.surface_line_bytes`: its arrays, ``states``
    among them, and points, float64 of ``nx`` points) and the files' headers; with
    ``output = "xdmf"`` and ``mesh``, the series' mesh file, written once, is added (points
    ``(nx + 1)(ny + 1) x 2`` float64, quadrilaterals ``nx ny x 4`` int32).
    """
    cells = int(nx) * int(ny)
    fields = None if run.get("fields", "all") == "all" else run["fields"]
    arrays = sum(d.itemsize for d in frame_dtypes(run.get("precision", "float64"),
                                                  fields).values())
    out = arrays * cells + surface_line_bytes(nx, states) + _HEADER_BYTES
    if mesh and run.get("output", "vtk") == "xdmf":
        out += (int(nx) + 1) * (int(ny) + 1) * 2 * 8 + cells * 4 * 4
    return out


def check_fields(precision="float64", fields=None):
    """``(precision, fields)`` checked: one of :data:`PRECISIONS`, names of :data:`SILO_FIELDS`.

    ``fields=None`` gives all of :data:`SILO_FIELDS`; ``"lab"`` gives
    :data:`LAB_FIELDS`.  Raises :class:`ParameterError` with one line.
    """
    if precision not in PRECISIONS:
        raise ParameterError(f"precision = {quote(precision)}: one of {', '.join(PRECISIONS)}")
    if fields is None:
        return precision, SILO_FIELDS
    if fields == "lab":
        return precision, LAB_FIELDS
    if isinstance(fields, (str, bytes)) or not hasattr(fields, "__iter__"):
        raise ParameterError(f"fields = {quote(fields)}: a list of names from "
                             f"{', '.join(SILO_FIELDS)}, or 'lab'")
    fields = tuple(fields)
    bad = [f for f in fields if f not in SILO_FIELDS]
    if bad or not fields or len(set(fields)) != len(fields):
        raise ParameterError(f"fields = {quote(list(fields))}: distinct names from "
                             f"{', '.join(SILO_FIELDS)} (at least one)")
    return precision, fields


def deposit_arrays(silo, precision="float64", fields=None):
    """The cell arrays of a deposit frame: ``{name: (ny, nx) array}`` in :data:`SILO_FIELDS` order.

    Arrays of :data:`VIEW_FIELDS` are cast to ``precision``; ``volume1`` and
    ``volume2`` stay float64 (they are volumes summed by analysis); the
    checkpoint keeps the exact state either way.
    """
    dtypes = frame_dtypes(precision, fields)
    all_fields = silo.deposit.fields(tuple(dtypes))
    return {name: np.ascontiguousarray(all_fields[name], dtype=dtype)
            for name, dtype in dtypes.items()}


def silo_datasets(silo, precision="float64", fields=None):
    """The frame of a silo: ``{"deposit": (ImageData, "vti"), "surface": (PolyData, "vtp")}``.

    Parameters
    ----------
    silo : Silo
        The model.
    precision : {"float64", "float32"}
        The type of the viewing arrays (``phi1, phi2, fill, t_laid, floor``);
        float32 halves them and keeps 7 significant digits, far below what a
        picture shows.  ``volume1, volume2`` and the surface line stay float64.
    fields : sequence of str or "lab", optional
        The deposit arrays to write (default all of :data:`SILO_FIELDS`, as
        always); ``"lab"`` is :data:`LAB_FIELDS`.

    The defaults give today's frame exactly: seven float64 arrays.
    """
    import pyvista as pv
    dep = silo.deposit
    arrays = deposit_arrays(silo, precision, fields)
    grid = pv.ImageData(dimensions=(dep.nx + 1, dep.ny + 1, 1), spacing=(dep.dx, dep.dy, 1.0),
                        origin=(0.0, 0.0, 0.0))
    for name, arr in arrays.items():
        grid.cell_data[name] = arr.ravel()  # x fastest, row 0 = floor
    grid.field_data["time"] = np.array([silo.t])
    return {"deposit": (grid, "vti"), "surface": surface_dataset(silo)}


def surface_dataset(silo):
    """The surface line of a silo frame: ``(PolyData, "vtp")``; arrays ``h, R1, R2, theta, phi1``,
    then ``P1`` and/or ``flowing`` when the flow law has them (``silo.flow.cell_states``).

    Always float64 (``nx`` values: nothing to save); ``P1`` is ``silo.P1`` (the
    percolated small grains, a thickness, docs/model.md, section 6.10.1),
    ``flowing`` is ``silo.flowing`` (1 flowing, 0 static, section 6.10.2), at
    the frame's time (:func:`~fipy_granular.io.vtk.surface_line`).  A run
    writing its deposit as XDMF writes this with ``VTKSeries.write_datasets(t,
    {"surface": surface_dataset(silo)})``.
    """
    return surface_line(silo, silo.x)


def silo_mesh(silo):
    """The deposit's cells as quadrilaterals: ``(points (n, 2), cells (nx ny, 4) int32)``.

    Cell ``j nx + i`` is column ``i``, row ``j`` (x fastest, row 0 at the
    floor), the order of :func:`silo_datasets`.
    """
    dep = silo.deposit
    nx, ny = dep.nx, dep.ny
    xs, ys = np.meshgrid(np.arange(nx + 1) * dep.dx, np.arange(ny + 1) * dep.dy)
    points = np.column_stack([xs.ravel(), ys.ravel()])
    j, i = np.divmod(np.arange(nx * ny, dtype=np.int64), nx)
    p = j * (nx + 1) + i
    cells = np.column_stack([p, p + 1, p + nx + 2, p + nx + 1]).astype(np.int32)
    return points, cells


class DepositXDMF:
    """The deposit of a silo as an XDMF + HDF5 series (the mesh written once).

    ``precision`` and ``fields`` as :func:`silo_datasets`; default float32 and
    ``"lab"`` (``phi1, fill, t_laid``): the series is for viewing, the
    checkpoint holds the exact state.  ``frames`` and ``scale`` (the factor of the
    points' coordinates) as :class:`~fipy_granular.io.xdmf.XDMFSeries`.
    """

    def __init__(self, directory, frames=None, precision="float32", fields="lab", scale=1.0):
        from ...io.xdmf import XDMFSeries
        self.precision, self.fields = check_fields(precision, fields)
        self.series = XDMFSeries(directory, stem="deposit", frames=frames, scale=scale)
        self._mesh = None

    def write(self, silo, interrupt=None):
        """Write the deposit of ``silo`` as the next frame; returns the frame's file name.

        ``interrupt()`` (optional) is called once the frame's arrays are built and before
        each is compressed (:meth:`~fipy_granular.io.xdmf.XDMFSeries.write`)."""
        dep = silo.deposit
        key = (dep.nx, dep.ny, dep.dx, dep.dy)
        if self._mesh is None or self._mesh[0] != key:
            self._mesh = (key, silo_mesh(silo))
        points, cells = self._mesh[1]
        arrays = {k: a.ravel() for k, a in deposit_arrays(silo, self.precision,
                                                          self.fields).items()}
        return self.series.write(silo.t, points, cells, arrays, interrupt=interrupt)


def frame_writers(out, frames, run, scale=1.0, interrupt=None):
    """Handlers ``fn(silo)`` that write one frame into ``out`` (``frames``: already written).

    ``run`` is a config's ``[run]``: ``output`` "vtk" (a ``.pvd`` series of
    ``.vti``/``.vtp``) or "xdmf" (the deposit as one XDMF + HDF5 series, the
    surface line in VTK), ``precision`` and ``fields``; ``scale`` multiplies the
    points' coordinates of both series (``run.coordinates = "physical"``: the grain
    size in metres; :func:`~fipy_granular.geometries.base.coordinate_scale`);
    ``interrupt`` is called between the parts of a large (XDMF) frame
    (:meth:`DepositXDMF.write`).
    """
    from ...io.vtk import VTKSeries
    fields = None if run.get("fields", "all") == "all" else run["fields"]
    precision = run.get("precision", "float64")
    if run.get("output", "vtk") == "xdmf":
        deposit = DepositXDMF(out, frames=frames, precision=precision, fields=fields,
                              scale=scale)
        line = VTKSeries(out, frames=frames, scale=scale)
        return [lambda m: deposit.write(m, interrupt),
                lambda m: line.write_datasets(m.t, {"surface": surface_dataset(m)})]
    series = VTKSeries(out, frames=frames, scale=scale)
    return [lambda m: series.write_datasets(m.t, silo_datasets(m, precision, fields))]
