"""The deposit: what has been laid down, on a FiPy Grid2D of the silo cross-section.

Each column of the cross-section [0, L] x [0, H] is a stack of cells filled
from the floor up.  On top of the stack lies the *surface layer*, of
thickness ``surface_layer`` (default one grain, ``d = v / gamma``): the
static phase just below the interface, whose composition is the ``phi`` the
exchange sees (section "Theoretical formalism").

- Accretion (net capture): the laid material has the composition
  ``-Gamma_a / (dh/dt)`` (docs/model.md, section 2.5), cut into [0, 1] (a species being set
  rolling while the other is captured lays down the captured one only); it
  joins the surface layer, and what exceeds the layer's thickness passes
  into the stack at the layer's composition.
- Erosion (net pick-up): what is picked up has the composition stored there:
  first the surface layer, then the stack; the layer is refilled from the
  stack beneath.  A bare floor is never eroded.

Each species is conserved exactly: the volumes exchanged are the ones this
module settles, and the surface flow applies those.  The module knows nothing
of how the surface flow is computed.
"""


import numpy as np
from .._jit import njit

from ..errors import ParameterError, check_finite, quote
from .columns import _FULL, _pull, _push
from .surface_layer import (RENEWALS, layer_composition, stacked_composition,
                            surface_composition)

__all__ = ["Deposit", "exchange_all", "surface_composition", "stacked_composition", "RENEWALS",
           "layer_composition"]


@njit(cache=True)
def exchange_all(q1, q2, t, layer_volume, layer1, layer2, layert,
                 vol1, vol2, tsum, cap, colvol, top, out1, out2):
    """Settle the exchange of one step in every column.

    ``q_a`` is the volume of species a proposed to go from the static to the
    rolling phase in a column (negative: captured).  ``out_a`` receives the
    volumes actually exchanged.  Returns the index of a column that overflows
    the silo, or -1.

    Accretion lays ``-q_a`` cut to the captured composition (eq. dot_h,
    ``phi_a dh/dt = -Gamma_a``; docs/model.md, section 2.5) on the surface layer and passes the excess over
    ``layer_volume`` into the stack; erosion picks up from the surface layer,
    then the stack, never the floor, and refills the layer from the stack.
    Columns with nothing proposed (``q_1 + q_2 = 0``) are skipped first.
    """
    n = q1.shape[0]
    ny = cap.shape[0]
    for i in range(n):
        a = q1[i]
        q = a + q2[i]
        if q == 0.0:  # nothing exchanged (the common case ahead of the heap's toe)
            out1[i] = 0.0
            out2[i] = 0.0
            continue
        L1 = layer1[i]
        L2 = layer2[i]
        s = L1 + L2
        if q < 0.0:  # accretion
            tot = -q
            c1 = min(max(-a / tot, 0.0), 1.0)
            l1 = c1 * tot
            l2 = tot - l1
            L1 += l1
            L2 += l2
            Lt = layert[i] + tot * t
            s += tot
            if s > layer_volume:
                fr = (s - layer_volume) / s
                e1 = L1 * fr
                e2 = L2 * fr
                et = Lt * fr
                # _push's fast path written out (the common case: the top cell takes it all);
                # a call in this loop, even inlined, costs ~30 ns a column
                total = e1 + e2
                j = top[i]
                done = total <= 0.0
                if not done and j < ny:
                    c = cap[j, i]
                    room = c - vol1[j, i] - vol2[j, i]
                    if total <= room and room > _FULL * c and c != 0.0:
                        vol1[j, i] += e1
                        vol2[j, i] += e2
                        tsum[j, i] += et
                        colvol[i] += total
                        done = True
                if not done and not _push(i, e1, e2, et, vol1, vol2, tsum, cap, colvol, top):
                    layer1[i] = L1
                    layer2[i] = L2
                    layert[i] = Lt
                    return i
                L1 -= e1
                L2 -= e2
                Lt -= et
            layer1[i] = L1
            layer2[i] = L2
            layert[i] = Lt
            out1[i] = -l1
            out2[i] = -l2
        else:  # erosion, from the surface layer then the stack; never the floor
            q = min(q, s + colvol[i])
            r1 = 0.0
            r2 = 0.0
            if s > 0.0:
                tl = min(q, s)
                if tl == s:
                    r1 = L1
                    r2 = L2
                    L1 = 0.0
                    L2 = 0.0
                    layert[i] = 0.0
                else:
                    fr = tl / s
                    r1 = L1 * fr
                    r2 = L2 * fr
                    L1 -= r1
                    L2 -= r2
                    layert[i] -= layert[i] * fr
                q -= tl
            if q > 0.0:
                p1, p2, pt = _pull(i, q, vol1, vol2, tsum, colvol, top)
                r1 += p1
                r2 += p2
            need = layer_volume - L1 - L2
            cv = colvol[i]
            if need > 0.0 and cv > 0.0:
                # _pull's fast path written out (the top cell holds more than is needed)
                j = top[i]
                rem = min(need, cv)
                done = False
                if j < ny:
                    v1 = vol1[j, i]
                    v2 = vol2[j, i]
                    c = v1 + v2
                    if c > 0.0 and rem < c:
                        ts = tsum[j, i]
                        fr = rem / c
                        p1 = v1 * fr
                        p2 = v2 * fr
                        pt = ts * fr
                        vol1[j, i] = v1 - p1
                        vol2[j, i] = v2 - p2
                        tsum[j, i] = ts - pt
                        colvol[i] = max(cv - rem, 0.0)
                        done = True
                if not done:
                    p1, p2, pt = _pull(i, need, vol1, vol2, tsum, colvol, top)
                L1 += p1
                L2 += p2
                layert[i] += pt
            layer1[i] = L1
            layer2[i] = L2
            out1[i] = r1
            out2[i] = r2
    return -1


@njit(cache=True)
def _merge_layer(vol1, vol2, tsum, cap, colvol, top, layer1, layer2, layert, tiny, cell,
                 views, v1, v2, ts, phi1, t_laid, fill):
    """The stack with the surface layer laid on top (``_push`` on copies ``v1, v2, ts``)
    and, with ``views``, a cell's ``phi1 = v1 / tot`` and ``t_laid = ts / tot`` where it
    holds more than ``tiny`` (``tot = v1 + v2``; NaN elsewhere) and ``fill = tot / cell``
    where it has room (NaN inside the floor).  One compiled pass over the deposit: the
    frames' arrays at the cost of writing them."""
    ny, nx = vol1.shape
    for j in range(ny):
        for i in range(nx):
            v1[j, i] = vol1[j, i]
            v2[j, i] = vol2[j, i]
            ts[j, i] = tsum[j, i]
    colv = colvol.copy()
    tp = top.copy()
    for i in range(nx):
        _push(i, layer1[i], layer2[i], layert[i], v1, v2, ts, cap, colv, tp)
    if not views:
        return
    for j in range(ny):
        for i in range(nx):
            tot = v1[j, i] + v2[j, i]
            if tot > tiny:
                phi1[j, i] = v1[j, i] / tot
                t_laid[j, i] = ts[j, i] / tot
            else:
                phi1[j, i] = np.nan
                t_laid[j, i] = np.nan
            fill[j, i] = tot / cell if cap[j, i] > 0.0 else np.nan


def _cell_books(ny, nx):
    """``vol1, vol2, tsum, cap``: four zeroed (ny, nx) views of one (ny, nx, 4) block.

    A cell's four numbers share 32 aligned bytes, so the settling of a column's top cell
    (:func:`exchange_all`) reads one cache line, not four lines of four arrays (measured:
    half the time of the settling on the laboratory cell).  The values, and so every
    result, are those of four separate arrays; the checkpoints hold copies.
    """
    raw = np.zeros(ny * nx * 4 + 4)
    skip = (-raw.ctypes.data % 32) // 8  # numpy aligns to 16 bytes: start on 32
    block = raw[skip: skip + ny * nx * 4].reshape(ny, nx, 4)
    return tuple(block[:, :, k] for k in range(4))


class Deposit:
    """Volumes laid in the silo cross-section, cell by cell.

    Parameters
    ----------
    length, height : float
        The cross-section [0, L] x [0, H].
    nx, ny : int
        Cells across and up; ``nx`` matches the surface mesh.
    floor : array_like, optional
        Floor height at the ``nx`` column centres (default flat, 0).  Cells
        below the floor hold nothing.
    surface_layer : float
        Thickness of the surface layer (length).

    Attributes
    ----------
    volume1, volume2 : ndarray, shape (ny, nx)
        Volume (area per unit cell width) of each species in each cell, row 0
        at the floor, the surface layer included.
    phi1 : ndarray
        Composition of each occupied cell (NaN where empty).
    t_laid : ndarray
        Mean time at which the material of a cell reached the static phase.
    fill : ndarray
        Occupied fraction of each cell; NaN inside the floor.

    :meth:`fields` also gives ``floor``, the fraction of each cell below the floor.
    """

    def __init__(self, length, nx, height, ny, floor=None, surface_layer=1.0,
                 surface_renewal="mixed"):
        self.length = float(length)
        self.height = float(height)
        self.nx, self.ny = int(nx), int(ny)
        self.dx = self.length / self.nx
        self.dy = self.height / self.ny
        self.floor = np.zeros(self.nx) if floor is None else np.asarray(floor, dtype=float).copy()
        if self.floor.shape != (self.nx,):
            raise ParameterError(f"floor: needs {self.nx} heights, got shape {self.floor.shape}")
        if np.any(self.floor < 0) or np.any(self.floor >= self.height):
            raise ParameterError("floor: heights must lie in [0, height)")
        self.surface_layer = float(surface_layer)
        if surface_renewal not in RENEWALS:
            raise ParameterError(f"surface_renewal = {quote(surface_renewal)}: must be "
                                 "'mixed' or 'stacked'")
        self.surface_renewal = surface_renewal
        # "mixed": a layer store of that volume; "stacked": no store (everything laid goes
        # into the stack), the exchange reads the top surface_depth of the stack
        stacked = surface_renewal == "stacked"
        self.layer_volume = 0.0 if stacked else self.surface_layer * self.dx
        self.surface_depth = self.surface_layer * self.dx if stacked else 0.0
        rows = np.arange(self.ny)[:, None] * self.dy
        # the four books of a cell side by side (one cache line): a step settles each
        # column's top cell, and four arrays would cost four scattered lines a column
        self.vol1, self.vol2, self.tsum, self.cap = _cell_books(self.ny, self.nx)
        self.cap[...] = self.dx * np.clip(rows + self.dy - self.floor[None, :], 0.0, self.dy)
        self.colvol = np.zeros(self.nx)
        self.top = np.zeros(self.nx, dtype=np.int64)
        self.layer1 = np.zeros(self.nx)
        self.layer2 = np.zeros(self.nx)
        self.layert = np.zeros(self.nx)
        self._mesh = None

    # ------------------------------------------------------------- bookkeeping
    def lay_initial(self, thickness, phi1, t=0.0):
        """Fill each column with ``thickness`` of composition ``phi1`` (an initial heap)."""
        thickness = np.asarray(thickness, dtype=float)
        for i in range(self.nx):
            vol = thickness[i] * self.dx
            if vol <= 0:
                continue
            ok = _push(i, vol * phi1, vol * (1 - phi1), vol * t, self.vol1, self.vol2,
                       self.tsum, self.cap, self.colvol, self.top)
            if not ok:
                raise ParameterError(f"initial: the initial heap overflows height = {self.height}")
            p1, p2, pt = _pull(i, min(self.layer_volume, self.colvol[i]), self.vol1, self.vol2,
                               self.tsum, self.colvol, self.top)
            self.layer1[i], self.layer2[i], self.layert[i] = p1, p2, pt

    def surface_phi(self, R1, R2, out):
        """phi_1 the exchange sees over each column (:func:`surface_composition` or, with
        ``surface_renewal = "stacked"``, :func:`stacked_composition`), written into ``out``."""
        return layer_composition(self.layer1, self.layer2, self.vol1, self.vol2, self.top,
                                 self.surface_depth, R1, R2, out)

    def arrays(self):
        """The state arrays, in the order the compiled kernels take them."""
        return (self.layer1, self.layer2, self.layert, self.vol1, self.vol2, self.tsum,
                self.cap, self.colvol, self.top)

    def state(self):
        """Everything needed to restore this deposit (for checkpoints)."""
        return {k: getattr(self, k).copy() for k in
                ("vol1", "vol2", "tsum", "colvol", "top", "layer1", "layer2", "layert")}

    def restore(self, state):
        for k, val in state.items():
            getattr(self, k)[...] = val

    def stack_error(self, vol1, vol2, top):
        """Why volumes and column tops do not form stacks filled from the floor, or None.

        The books of :func:`exchange_all`: in every column the cells below
        ``top`` are full (to their capacity, ``cap``), the cell at ``top`` is
        partly filled and the cells above it are empty.  A checkpoint whose
        tops disagree with its volumes (in bounds, but crafted) would lay and
        erode grains in the wrong cells.
        """
        v = np.asarray(vol1) + np.asarray(vol2)
        rows = np.arange(self.ny)[:, None]
        top = np.asarray(top)[None, :]
        tol = 1e-9 * self.cap.max() if self.cap.size else 0.0
        above = rows > top
        below = rows < top
        if np.any(v[above] > tol):
            i = int(np.argmax(np.any(above & (v > tol), axis=0)))
            return f"column {i} holds grains above its top row {int(top[0, i])}"
        short = below & (v < self.cap * (1 - 1e-9) - tol)
        if np.any(short):
            i = int(np.argmax(np.any(short, axis=0)))
            return f"column {i} has an unfilled cell below its top row {int(top[0, i])}"
        return None

    # --------------------------------------------------------------- views
    def _merged(self, views=False):
        """Copies of the stack with the surface layer laid on top (:func:`_merge_layer`);
        with ``views`` also ``phi1, t_laid, fill`` as :meth:`fields` defines them."""
        shape = (self.ny, self.nx)
        out = [np.empty(shape) for _ in range(6 if views else 3)]
        _merge_layer(self.vol1, self.vol2, self.tsum, self.cap, self.colvol, self.top,
                     self.layer1, self.layer2, self.layert, 1e-9 * self.dx * self.dy,
                     self.dx * self.dy, views, *out[:3], *(out[3:] if views else out[:3]))
        return out

    @property
    def volume1(self):
        return self._merged()[0]

    @property
    def volume2(self):
        return self._merged()[1]

    def fields(self, names=None):
        """``phi1, phi2, fill, t_laid, volume1, volume2, floor`` as (ny, nx) arrays.

        ``names`` (optional): the arrays wanted; ``phi2`` and ``floor``, two more passes
        over the deposit, are computed only when wanted (a lab frame writes neither)."""
        v1, v2, _, phi1, t_laid, fill = self._merged(views=True)
        want = (lambda k: True) if names is None else (lambda k: k in names)
        out = dict(phi1=phi1, phi2=1.0 - phi1 if want("phi2") else None, fill=fill,
                   t_laid=t_laid, volume1=v1, volume2=v2,
                   floor=1.0 - self.cap / (self.dx * self.dy) if want("floor") else None)
        return {k: a for k, a in out.items() if a is not None}

    @property
    def phi1(self):
        return self.fields()["phi1"]

    @property
    def t_laid(self):
        return self.fields()["t_laid"]

    @property
    def fill(self):
        return self.fields()["fill"]

    def totals(self):
        """Volume of each species in the deposit (stack and surface layer)."""
        # summed as contiguous arrays: the order of numpy's pairwise sum, whatever the views
        return (float(np.ascontiguousarray(self.vol1).sum() + self.layer1.sum()),
                float(np.ascontiguousarray(self.vol2).sum() + self.layer2.sum()))

    def surface_height(self):
        """Height of the static surface over each column, from the bookkeeping."""
        return self.floor + (self.colvol + self.layer1 + self.layer2) / self.dx

    @property
    def x(self):
        return (np.arange(self.nx) + 0.5) * self.dx

    #: the name of the horizontal coordinate (in messages and measurements)
    coordinate = "x"

    @property
    def span(self):
        """``(start, end)`` of the horizontal coordinate: ``(0, L)``."""
        return 0.0, self.length

    def column_of(self, x):
        """The column holding the position ``x`` (in :attr:`span`); ParameterError outside it."""
        x = check_finite(self.coordinate, x)
        lo, hi = self.span
        if not lo <= x <= hi:
            raise ParameterError(f"{self.coordinate} = {quote(x)}: must lie in [{lo:g}, {hi:g}]")
        return min(int((x - lo) / self._column_width), self.nx - 1)

    @property
    def _column_width(self):
        return self.dx

    @property
    def y(self):
        return (np.arange(self.ny) + 0.5) * self.dy

    @property
    def mesh(self):
        """The cross-section as a FiPy ``Grid2D`` (cell k = row k // nx, column k % nx)."""
        if self._mesh is None:
            from fipy import Grid2D
            self._mesh = Grid2D(dx=self.dx, dy=self.dy, nx=self.nx, ny=self.ny)
        return self._mesh

    def cell_variable(self, name="phi1"):
        """A field of :meth:`fields` as a FiPy ``CellVariable`` on :attr:`mesh`."""
        from fipy import CellVariable
        return CellVariable(mesh=self.mesh, name=name, value=self.fields()[name].ravel())
