"""The state of a surface flow on a column deposit, and how a state is checked.

What the 2-D cell and the cylinder share (:class:`SurfaceOnDeposit`): the
surface h, the rolling layers R_1, R_2 on the cells of the surface and the
deposit of :mod:`.deposit` beneath; the start of the surface
(:func:`start_surface`, :func:`heap_line`); and the one spec of their
checkpoints (:func:`column_state_spec`), checked by
:func:`fipy_granular.errors.check_state`.
"""

import math

import numpy as np

from ..errors import (CheckpointError, ParameterError, SimulationError, check_state, quote)
from .kernel import downhill_angle
from ..physics.mixture import check_angle
from .stepping import BROKEN, FULL, MAX_STEPS, THETA_MAX

__all__ = ["SurfaceOnDeposit", "start_surface", "heap_line", "area_to_heap", "column_state_spec",
           "default_cells", "default_rows", "fill_height", "CELLS_PER_GRAIN", "ROW_BUDGET",
           "COARSEST_ROW"]

#: cells per grain size of the default grid along the slope (the 2-D silo's ``nx``, the
#: cylinder's ``nr``): the layer wavelength converges at first order in dx/d, within about
#: 2.5% of the dx = d/4 grid at d/2 (README, "Grid"; docs/model.md, section 6.6;
#: ``python scripts/nx_convergence.py``)
CELLS_PER_GRAIN = 2


def default_cells(span, grain_size=1.0, least=3):
    """The default number of cells along a slope of length ``span``: ``CELLS_PER_GRAIN`` per
    grain size, ``ceil(2 span / d)``, at least ``least``.

    The one rule of the 2-D silo's ``nx`` (``span = L``) and the cylinder's ``nr``
    (``span = r_w``, so ``dr = (r_w - r_s) / nr <= d/2``), for the configs, their dry
    runs and the Python API alike.  ``span / d`` is rounded to 9 digits first, so a width
    given in laboratory units (``"30 cm"`` of 0.8 mm grains: 375.00000000000006 d) gets
    the cells of the round number (750).
    """
    cells = round(CELLS_PER_GRAIN * float(span) / float(grain_size), 9)
    if not math.isfinite(cells):
        raise ParameterError(f"span = {quote(span)}: must be finite")
    return max(int(least), int(math.ceil(cells)))


#: deposit cells (columns x rows) past which the default rows grow coarser than d/2
ROW_BUDGET = 10_000_000
#: the coarsest default row, in grain sizes (README, "The grid follows the width": rows up to
#: 2 d move the wavelength by 0.2% at dx = d/2; scripts/grid_convergence.py)
COARSEST_ROW = 2.0


def default_rows(height, grain_size=1.0, columns=None):
    """The default number of cell rows of a deposit ``height`` high: ``CELLS_PER_GRAIN`` per
    grain size, ``ceil(2 H / d)`` (the configs' ``silo.ny`` and ``cylinder.nz``, and the
    Python API's ``ny`` and ``nz``).  ``H / d`` is rounded to 9 digits first, as in
    :func:`default_cells`: a height of whole grains in the mixture's units (111 d of 0.1)
    gets the rows of the round number (222), as its config does.

    With ``columns`` (the deposit's ``nx`` or ``nr``), a deposit past :data:`ROW_BUDGET`
    cells gets as many rows as the budget allows, but never rows coarser than
    :data:`COARSEST_ROW` grain sizes (an industrial silo: its memory and disk fall by up to
    4 times; the surface flow does not read the rows, which only record what was laid, so
    the layers' wavelength moves by 0.2% while their recorded swing blurs, 0.89 to 0.81 at
    2 d; README, "The grid follows the width")."""
    fine = max(1, int(math.ceil(round(CELLS_PER_GRAIN * float(height) / float(grain_size), 9))))
    if columns is None or fine * int(columns) <= ROW_BUDGET:
        return fine
    coarse = max(1, int(math.ceil(round(float(height) / (COARSEST_ROW * float(grain_size)),
                                        9))))
    return max(coarse, min(fine, ROW_BUDGET // int(columns)))


def fill_height(initial, foot, steepest, from_wall, poured, width, margin, scale=1.0):
    """The height of deposit a fill needs: the highest of the initial surface and the
    steepest heap rising from the wall's foot (``foot + steepest * from_wall * scale``),
    plus the area ``poured`` spread over ``width``, plus ``margin`` (the pour column's
    first rolling layer).  The one rule of a config's default ``silo.height`` (its plan)
    and of ``fg.Silo(..., height=None)``."""
    return (float(np.max(np.maximum(initial, foot + steepest * from_wall * scale)))
            + poured / width + margin)


def heap_line(floor, foot, slope, from_wall, scale=1.0):
    """A heap of slope ``slope`` (tan of its angle) resting on the foot of the wall.

    ``max(floor, foot + slope * from_wall * scale)`` at each cell: the
    initial heap of a silo or a cylinder (:func:`start_surface`), and the
    heap whose area a fill pours before its rise is counted (the plans of
    the configs and :func:`~fipy_granular.geometries.silo.model.fill_duration`).
    ``from_wall`` is the distance of each cell from the wall's foot (x in the
    2-D cell, r_w - r in the cylinder), in units of ``scale``.
    """
    return np.maximum(floor, foot + slope * from_wall * scale)


def area_to_heap(heap, initial, length, n):
    """The area (per unit width) between ``initial`` and ``heap`` on ``n`` equal cells of
    ``[0, length]``, never negative: what a 2-D fill pours before its rise counts."""
    return max(float(np.sum(heap - initial) * length / n), 0.0)


#: bounds of the flow laws' per-cell state variables (docs/model.md, sections 6.10.1-2):
#: the percolated small grains P1 (volume per cell width, >= 0) and the flowing flag (0, 1)
CELL_STATE_BOUNDS = {"P1": (0.0, None), "flowing": (0.0, 1.0)}


def column_state_spec(n, rows, extra=()):
    """What a checkpoint of a surface on a column deposit holds: ``name -> (shape, kind, lo, hi)``.

    ``n`` cells of the surface (columns), ``rows`` rows of the deposit; ``extra`` the
    names of the flow law's per-cell state variables
    (:attr:`fipy_granular.physics.flow.FlowLaw.cell_states`, bounds
    :data:`CELL_STATE_BOUNDS`), present only when the law uses them: a checkpoint of a
    model without them holds what it always held.
    Shapes, dtypes (``"f"`` float64, ``"i"`` int64), finiteness and bounds
    (the column tops index the deposit rows) are checked before any compiled
    code touches a restored state.  R may hold round-off below zero (a step
    accepts R >= -1e-12, :func:`.stepping.end_step`): so may its checkpoint.  The step
    count is at most :data:`~.stepping.MAX_STEPS` (an int64 with room to count on).
    """
    spec = dict(h=((n,), "f", None, None), R1=((n,), "f", -1e-12, None),
                R2=((n,), "f", -1e-12, None), t=((), "f", 0.0, None),
                steps=((), "i", 0, MAX_STEPS))
    for k in ("vol1", "vol2", "tsum"):
        spec[k] = ((rows, n), "f", 0.0, None)
    for k in ("colvol", "layer1", "layer2", "layert"):
        spec[k] = ((n,), "f", 0.0, None)
    spec["top"] = ((n,), "i", 0, rows)
    for name in extra:
        spec[name] = ((n,), "f") + CELL_STATE_BOUNDS[name]
    return spec


def start_surface(mixture, centres, from_wall, floor=None, initial="empty", heap_angle=None):
    """The floor and the initial static surface of a silo (2-D cell or cylinder), checked.

    Parameters
    ----------
    mixture : Mixture
    centres : ndarray
        Cell centres (x, or r), where ``floor`` is evaluated.
    from_wall : ndarray
        Distance of each centre from the foot of the wall the heap rests on
        (x in the 2-D cell; r_w - r in the cylinder).
    floor : array_like or callable, optional
        Floor height at the centres (or a function of them); default flat, 0.
    initial : {"empty", "heap"} or array_like
        An empty silo, a heap at ``heap_angle`` rising from the wall's foot, or
        the initial surface at the centres.
    heap_angle : float, optional
        Degrees; default the mean of the two pure repose angles.

    Returns
    -------
    (ndarray, ndarray, float or None)
        The floor, the initial surface and the heap angle used (None unless a heap).
    """
    n = len(centres)
    if floor is None:
        b = np.zeros(n)
    elif callable(floor):
        b = np.asarray(floor(centres), dtype=float) * np.ones(n)
    else:
        b = np.asarray(floor, dtype=float)
    if b.shape != (n,) or not np.all(np.isfinite(b)):
        raise ParameterError(f"floor: must give {n} finite heights")
    if heap_angle is not None:  # checked whatever the start, as a config's silo.heap_angle
        heap_angle = check_angle("heap_angle", heap_angle)  # degrees, not radians
    if isinstance(initial, str):
        if initial == "empty":
            return b, b.copy(), None
        if initial != "heap":
            raise ParameterError(f"initial = {quote(initial)}: must be 'empty', 'heap' or an "
                                 "array")
        t11, t22, _, _ = mixture.angles
        ang = math.degrees(0.5 * (t11 + t22)) if heap_angle is None else heap_angle
        foot = b[int(np.argmin(from_wall))]
        return b, heap_line(b, foot, math.tan(math.radians(ang)), from_wall), ang
    h0 = np.asarray(initial, dtype=float)
    if h0.shape != (n,) or not np.all(np.isfinite(h0)):
        raise ParameterError(f"initial: a profile needs {n} finite heights")
    if np.any(h0 < b - 1e-12):
        raise ParameterError("initial: the profile lies below the floor")
    return b, h0, None


class SurfaceOnDeposit:
    """What the 2-D silo and the cylinder share: a surface flow on a column deposit.

    A subclass sets ``deposit``, ``mixture``, ``small_angle``, the step
    parameters and the cell width ``_spacing`` (dx, dr), calls :meth:`_start`
    at the end of its constructor, and gives ``_poured()`` (volumes poured
    since t = 0), ``_rolling(R)`` (the volume of a rolling layer) for the
    mass balance, ``frame_datasets()`` (a frame of its ParaView series) and
    ``_cell_name`` (what a message calls a cell: "column", "ring").
    The deposit's books per unit cell width (``deposit.dx``; 1 for the
    cylinder, whose books are per unit ring area) make the checks of
    :meth:`restore` the same for both.
    """

    def _start(self):
        """The surface of the laid deposit, nothing rolling, time zero."""
        n = self.deposit.nx
        self.h = self.deposit.surface_height()
        self.R1 = np.zeros(n)
        self.R2 = np.zeros(n)
        self.t = 0.0
        self.steps = 0
        self.wall_time = 0.0
        self._initial_totals = self.deposit.totals()
        self._table = self.mixture.collision_table(theta_max=THETA_MAX)
        self._fipy = None
        self._writers = {}
        self._cell_states = {}  # the flow law's per-cell state, name -> array (checkpointed)

    @property
    def theta(self):
        """Upwinded downhill angle of each cell (radians), the one the exchange sees."""
        return downhill_angle(self.h, self._spacing, self.small_angle, np.empty(self.h.size))

    @property
    def phi1(self):
        """Composition phi_1 of the static surface layer."""
        return self.deposit.surface_phi(self.R1, self.R2, np.empty(self.h.size))

    def mass_balance(self):
        """Poured, rolling and deposited volume of each species, and the relative residual."""
        out = {}
        dep = self.deposit.totals()
        total = self._poured()
        for a, R in enumerate((self.R1, self.R2)):
            poured = total[a]
            rolling = self._rolling(R)
            deposited = dep[a] - self._initial_totals[a]
            scale = max(poured, 1e-300)
            out[f"species{a + 1}"] = dict(poured=poured, rolling=rolling, deposited=deposited,
                                          relative_residual=(poured - rolling - deposited) / scale)
        return out

    _cell_name = "cell"

    def _raise_on(self, status, where):
        """A :class:`SimulationError` for a compiled loop's status FULL or BROKEN, one line."""
        if status == FULL:
            raise SimulationError(f"the deposit reached the top of the silo (height = "
                                  f"{self.height:g}) in {self._cell_name} {where} at t = "
                                  f"{self.t:.6g}: give a larger height")
        if status == BROKEN:
            knobs = (f"fast_cfl (now {self.fast_cfl:g}) or fast_uphill (now "
                     f"{self.fast_uphill:g})" if self._fast else
                     f"cfl (now {self.cfl:g}) or gamma_dt (now {self.gamma_dt:g})")
            raise SimulationError(f"the state turned non-finite or negative in "
                                  f"{self._cell_name} {where} at t = {self.t:.6g} (step "
                                  f"{self.steps}): lower {knobs}")

    def run(self, until, output=None, every=None, progress=None, on_frame=None,
            overwrite=False):
        """Fill until time ``until``, writing a ParaView series every ``every`` of time.

        Frames fall at whole multiples of ``every`` (and at ``until``), so a
        run resumed from any saved state takes exactly the steps the
        uninterrupted run takes.  Time is owned by a
        :class:`~fipy_granular.run.controller.Controller`; this is a short way
        to drive one (``fipy-granular run`` adds checkpoints and signals).

        Parameters
        ----------
        until : float
            End time.
        output : str or Path, optional
            Directory for the VTK series (``deposit.pvd``, ``surface.pvd``).
        every : float, optional
            Interval of simulated time between frames (default ``until / 20``).
        progress : callable, optional
            Called as ``progress(model)`` between chunks of steps (about four
            times a second).
        on_frame : callable, optional
            Called as ``on_frame(model)`` at each frame after the start (after
            the writers).
        overwrite : bool
            Replace an earlier run of the package in ``output`` (only the
            package's files are removed); without it such a directory is
            refused.  Later runs of this same model continue its series.

        Returns
        -------
        self
        """
        from ..io.vtk import series_for
        from ..run.drive import run_to
        writer = None if output is None else series_for(self._writers, output, overwrite)
        write = None if writer is None else (
            lambda m: writer.write_datasets(m.t, m.frame_datasets()))
        return run_to(self, until, every, write, progress, on_frame)

    @property
    def cells(self):
        """Cells a step updates (the surface mesh), for sizing chunks of steps."""
        return self.deposit.nx

    def state_spec(self):
        """What a checkpoint of this model must hold (:func:`column_state_spec`)."""
        return column_state_spec(self.deposit.nx, self.deposit.ny, tuple(self._cell_states))

    def state(self):
        """All that a checkpoint needs (arrays copied)."""
        return dict(h=self.h.copy(), R1=self.R1.copy(), R2=self.R2.copy(),
                    t=self.t, steps=self.steps, **self.deposit.state(),
                    **{k: a.copy() for k, a in self._cell_states.items()})

    def restore(self, state):
        """Take a state from :meth:`state` (a checkpoint); checked against :meth:`state_spec`.

        Raises :class:`~fipy_granular.errors.CheckpointError` when the state
        does not fit this model or does not hang together (the volumes of a
        column against its cells, the surface against the deposit).
        """
        check_state(state, self.state_spec())
        d = self.deposit
        v1, v2 = np.asarray(state["vol1"]), np.asarray(state["vol2"])
        tol = 1e-9 * d.dx * d.dy
        if np.any(v1 + v2 > d.cap + tol):
            raise CheckpointError("checkpoint: cell volumes exceed the cells' capacity")
        why = d.stack_error(v1, v2, state["top"])
        if why is not None:
            raise CheckpointError(f"checkpoint: the deposit's books do not hang together: {why}")
        if not np.allclose((v1 + v2).sum(axis=0), state["colvol"], rtol=1e-9,
                           atol=1e-9 * d.dx * d.dy):
            raise CheckpointError("checkpoint: column volumes do not add up (colvol)")
        if np.any(state["layer1"] + state["layer2"] > d.layer_volume * (1 + 1e-9) + tol):
            raise CheckpointError("checkpoint: surface layers thicker than surface_layer")
        surface = d.floor + (state["colvol"] + state["layer1"] + state["layer2"]) / d.dx
        if not np.allclose(state["h"], surface, rtol=1e-9, atol=1e-9 * d.dy):
            raise CheckpointError("checkpoint: the surface h does not match the deposit")
        t = float(state["t"])
        # a time-weight is the laying time times the volume: never later than t
        if np.any(state["tsum"] > t * (v1 + v2) * (1 + 1e-9) + t * tol) or np.any(
                state["layert"] > t * (state["layer1"] + state["layer2"]) * (1 + 1e-9) + t * tol):
            raise CheckpointError("checkpoint: laying times later than its time t (tsum, "
                                  "layert)")
        if "P1" in self._cell_states and np.any(
                state["P1"] > np.maximum(state["R1"], 0.0) * (1 + 1e-12) + 1e-300):
            raise CheckpointError("checkpoint: percolated small grains P1 exceed R1")
        if "flowing" in self._cell_states and np.any(
                (state["flowing"] != 0.0) & (state["flowing"] != 1.0)):
            raise CheckpointError("checkpoint: flowing is not 0 or 1 in every cell")
        previous = self.state()
        self._assign(state)
        why = self._balance_error()
        if why is not None:
            self._assign(previous)
            raise CheckpointError(f"checkpoint: {why}")

    def _assign(self, state):
        self.h[...] = state["h"]
        self.R1[...] = state["R1"]
        self.R2[...] = state["R2"]
        self.t = float(state["t"])
        self.steps = int(state["steps"])
        self.deposit.restore({k: state[k] for k in self.deposit.state()})
        for k, a in self._cell_states.items():
            a[...] = state[k]
        self._fipy = None  # rebuilt from the restored state at the next step

    def _balance_error(self):
        """Why the state breaks the conservation of a species (poured = rolling + laid), or None.

        A run conserves each species to round-off (1e-12 measured); a crafted
        state with a raised, emptied or swapped deposit or rolling layer does
        not (the residual is measured against the larger of what was poured and
        what the silo held at the start, tolerance 1e-9).
        """
        for name, sp in self.mass_balance().items():
            scale = max(sp["poured"], sum(self._initial_totals), 1e-300)
            residual = sp["poured"] - sp["rolling"] - sp["deposited"]
            if not abs(residual) <= 1e-9 * scale:
                return (f"the books of {name} do not balance: poured {sp['poured']:.6g}, rolling "
                        f"{sp['rolling']:.6g}, laid {sp['deposited']:.6g} since the start")
        return None
