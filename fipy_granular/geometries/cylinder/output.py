"""ParaView output of a cylindrical silo: the (r, z) section per frame, and a 3-D cut-away.

- :func:`datasets` gives a frame as the 2-D silo's :func:`~.vtk.silo_datasets`
  does: ``deposit`` is an ``ImageData`` of the (r, z) section ``[r_s, r_w] x
  [0, H]`` (x = r, y = z; cell arrays ``phi1, phi2, fill, t_laid, volume1,
  volume2, floor`` with true volumes, and ``ring_area``), ``surface`` a line
  along the static surface (point arrays ``h, R1, R2, theta, phi1``, then the
  flow law's per-ring states when it has them: ``P1`` with a
  ``percolation_speed``, ``flowing`` with a ``start_angle``;
  :func:`~fipy_granular.io.vtk.surface_line`).  A :class:`~.vtk.VTKSeries`
  writes them with ``write_datasets(model.t, datasets(model))``;
  :func:`frame_bytes` counts them for the dry run (the same names).
- :func:`write_3d` sweeps the occupied section round the axis (a cut-away of
  ``sweep`` degrees, default 270, so the inside shows) as an unstructured grid
  of hexahedra (``.vtu``), written atomically.  It is bounded: at most
  :data:`VIEW3D_CELLS` hexahedra (a large section is merged in blocks of k
  rings by k rows, each species' true volume kept, and swept in fewer
  segments); :func:`view3d_bytes` bounds its size for the dry run.
"""

import math
from pathlib import Path

import numpy as np

from ...errors import ParameterError, WriteError, quote
from ...io.atomic import atomic_write_bytes
from ...io.vtk import scale_points, serialize_dataset, surface_line, surface_line_bytes

__all__ = ["VIEW3D_CELLS", "SECTION_FIELDS", "datasets", "frame_bytes", "swept_grid",
           "view3d_bytes", "write_3d"]

#: the cell arrays of a frame's (r, z) section, in the order they are written (float64):
#: the deposit's fields (true volumes), then the rings' areas
SECTION_FIELDS = ("phi1", "phi2", "fill", "t_laid", "volume1", "volume2", "floor", "ring_area")

#: an allowance for the headers of a frame's files (the XML of the .vti and the .vtp)
_HEADER_BYTES = 16384


def datasets(model):
    """A frame: ``{"deposit": (ImageData, "vti"), "surface": (PolyData, "vtp")}``.

    The section's cell arrays are :data:`SECTION_FIELDS`; the surface line's
    point arrays those of :func:`~fipy_granular.io.vtk.surface_line`
    (``P1``, ``flowing`` when ``model.flow.cell_states`` has them).
    """
    import pyvista as pv
    dep = model.deposit
    grid = pv.ImageData(dimensions=(dep.nr + 1, dep.nz + 1, 1), spacing=(dep.dr, dep.dz, 1.0),
                        origin=(dep.spout_radius, 0.0, 0.0))
    fields = dep.fields()
    fields["ring_area"] = np.tile(dep.area, (dep.nz, 1))
    for name in SECTION_FIELDS:  # r fastest, row 0 = floor
        grid.cell_data[name] = np.ascontiguousarray(fields[name]).ravel()
    grid.field_data["time"] = np.array([model.t])
    return {"deposit": (grid, "vti"), "surface": surface_line(model, model.r)}


def frame_bytes(nr, nz, states=()):
    """Bytes of one frame of :func:`datasets` before compression: an upper bound for the dry run.

    The section's :data:`SECTION_FIELDS` (float64, ``nr nz`` values each), the
    surface line (:func:`~fipy_granular.io.vtk.surface_line_bytes` of ``nr``
    points with the flow law's per-ring ``states``, ``FlowLaw.cell_states`` or
    ``config.flow.cell_state_names`` of a config) and the files' headers.
    """
    return (len(SECTION_FIELDS) * 8 * int(nr) * int(nz) + surface_line_bytes(nr, states)
            + _HEADER_BYTES)


#: the 3-D view's budget: at most about this many hexahedra (a few MB compressed)
VIEW3D_CELLS = 200_000
#: bytes of the uncompressed view per hexahedron, an upper bound: 8 float64 points of
#: 3 coordinates, 8 int64 connectivity entries and an offset, a type byte, 3 float64 cell
#: arrays, the extraction's ids of cells and points (int64), XML's base64 (4/3)
VIEW3D_CELL_BYTES = math.ceil((8 * 3 * 8 + 8 * 8 + 8 + 1 + 3 * 8 + 8 + 8 * 8) * 4 / 3)


def _segments(sweep):
    """The default angular segments of a sweep: one per 5 degrees, 3 or more."""
    return max(int(math.ceil(sweep / 5.0)), 3)


def view3d_bytes(nr, nz, sweep=270.0, max_cells=VIEW3D_CELLS):
    """An upper bound of the uncompressed bytes of :func:`write_3d`'s file for a section of
    ``nr x nz`` cells (every cell occupied), with the XML's headers."""
    cells = min(int(max_cells), nr * nz * _segments(sweep))
    return cells * VIEW3D_CELL_BYTES + 16384


def _blocks(a, k):
    """Sums of ``a`` (nz, nr) over blocks of ``k x k`` cells (the last ones partial)."""
    nz, nr = a.shape
    pz, pr = -nz % k, -nr % k
    a = np.pad(a, ((0, pz), (0, pr)))
    return a.reshape((nz + pz) // k, k, (nr + pr) // k, k).sum(axis=(1, 3))


def coarsening(fill, sweep=270.0, segments=None, max_cells=VIEW3D_CELLS):
    """``(k, segments)`` of the 3-D view of a section whose ``fill`` is given.

    ``k = 1`` with the default segments (one per 5 degrees) when the occupied
    cells times the segments fit ``max_cells``; else the smallest ``k`` for which
    blocks of ``k`` rings by ``k`` rows, swept in at least one segment per 10
    degrees (or the ``segments`` given), fit, with as many segments (up to the
    default) as fit.
    """
    full = _segments(sweep) if segments is None else int(segments)
    least = max(int(math.ceil(sweep / 10.0)), 3) if segments is None else full
    occupied = (np.nan_to_num(fill) > 0).astype(np.int64)
    top, n1 = max(occupied.shape), int(occupied.sum())
    # a block holds at most k^2 occupied cells: no k below this one fits
    k = 1 if n1 * full <= max_cells else max(int(math.sqrt(n1 * least / max_cells)), 1)
    while True:
        n = int(np.count_nonzero(_blocks(occupied, k))) if k > 1 else n1
        if n * full <= max_cells:
            return k, full
        if n * least <= max_cells or k >= top:
            return k, max(min(full, max_cells // max(n, 1)), 3)
        k += 1


def _section(dep, f, k):
    """The section merged in blocks of ``k x k`` cells: ``(faces, zfaces, fields)``.

    A block's ``fill`` is its material's true volume over its true volume, its
    ``phi1`` and ``t_laid`` the means weighted by the material's true volume, so
    each species' volume is kept; ``k = 1`` is the section itself.
    """
    zf = np.arange(dep.nz + 1) * dep.dz
    if k == 1:
        return dep.faces, zf, {n: f[n] for n in ("phi1", "fill", "t_laid")}
    v1, v2 = _blocks(f["volume1"], k), _blocks(f["volume2"], k)
    tot = v1 + v2
    ts = _blocks(np.nan_to_num(f["t_laid"]) * (f["volume1"] + f["volume2"]), k)
    cellvol = np.broadcast_to(dep.area[None, :] * dep.dz, f["fill"].shape)
    blockvol = _blocks(cellvol, k)
    real = _blocks((~np.isnan(f["fill"])).astype(float), k) > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        phi1 = np.where(tot > 0, v1 / np.where(tot > 0, tot, 1.0), np.nan)
        t_laid = np.where(tot > 0, ts / np.where(tot > 0, tot, 1.0), np.nan)
        fill = np.where(real, tot / blockvol, np.nan)
    faces = np.append(dep.faces[::k], dep.faces[-1]) if dep.nr % k else dep.faces[::k]
    zfaces = np.append(zf[::k], zf[-1]) if dep.nz % k else zf[::k]
    return faces, zfaces, dict(phi1=phi1, fill=fill, t_laid=t_laid)


def swept_grid(model, sweep=270.0, segments=None, max_cells=VIEW3D_CELLS):
    """The occupied (r, z) section swept ``sweep`` degrees round the axis (UnstructuredGrid).

    Cells of the section that hold material (``fill > 0``) become ``segments``
    hexahedra each (default one per 5 degrees); cell arrays ``phi1, fill,
    t_laid``; field data ``time``, ``sweep_degrees`` and ``merged`` (k).  When
    that is more than ``max_cells`` hexahedra, blocks of k rings by k rows are
    merged (:func:`coarsening`, :func:`_section`: each species' true volume
    kept) and the segments lowered, to at most ``max_cells``.
    """
    import pyvista as pv
    sweep = float(sweep)
    if not (math.isfinite(sweep) and 0.0 < sweep <= 360.0):
        raise ParameterError(f"sweep = {quote(sweep)}: degrees in (0, 360]")
    dep = model.deposit
    f = dep.fields()
    k, nphi = coarsening(f["fill"], sweep, segments, max_cells)
    faces, zfaces, f = _section(dep, f, k)
    phi = np.radians(np.linspace(0.0, sweep, nphi + 1))
    rr, pp, zz = np.meshgrid(faces, phi, zfaces, indexing="ij")
    grid = pv.StructuredGrid(rr * np.cos(pp), rr * np.sin(pp), zz)
    # StructuredGrid cells: i (r) fastest, then j (phi), then k (z)
    for name in ("phi1", "fill", "t_laid"):
        grid.cell_data[name] = np.repeat(f[name][:, None, :], nphi, axis=1).ravel()
    occupied = np.repeat((np.nan_to_num(f["fill"]) > 0)[:, None, :], nphi, axis=1).ravel()
    solid = grid.extract_cells(np.nonzero(occupied)[0])
    solid.field_data["time"] = np.array([model.t])
    solid.field_data["sweep_degrees"] = np.array([sweep])
    if k > 1:
        solid.field_data["merged"] = np.array([k])
    return solid


def write_3d(model, path, sweep=270.0, max_cells=VIEW3D_CELLS, scale=1.0):
    """Write :func:`swept_grid` (at most ``max_cells`` hexahedra) to ``path`` (``.vtu``)
    atomically; returns the Path.  ``scale`` multiplies the points' coordinates
    (:func:`~fipy_granular.io.vtk.scale_points`; ``run.coordinates = "physical"``: the
    grain size in metres), the arrays stay as they are.

    Raises :class:`~fipy_granular.errors.WriteError` when the file cannot be
    written (the previous file, if any, is kept).
    """
    path = Path(path)
    if path.suffix != ".vtu":
        raise ParameterError(f"path = {quote(str(path))}: the 3-D view is a .vtu file")
    solid = scale_points(swept_grid(model, sweep, max_cells=max_cells), scale)
    try:
        blob = serialize_dataset(solid, "vtu")
    except (RuntimeError, MemoryError) as exc:
        raise WriteError(f"write {path}: {exc}") from None
    atomic_write_bytes(path, blob)
    return path
