"""The discharge of a filled 2-D silo through an outlet in its flat floor (issue 17, first part).

Model (docs/model.md, section 5.4)
----------------------------------
The deposit a fill laid (each species' volume per cell of its (ny, nx)
grid) leaves through an outlet of width D in the floor at the rate Q
(Beverloo's law, :func:`~.kinematic.beverloo_rate`, or given).  The bulk
moves with the stationary velocity of the kinematic model (Nedderman and
Tüzün, Powder Technol. 22, 243 (1979); :func:`~.kinematic.kinematic_field`):
the field does not depend on how high the material stands, and the top of
the material (where each column's fill ends) moves down with it.  Each
species is carried by the same face fluxes, conservatively, by a
flux-limited second-order split finite-volume scheme
(:mod:`.kernels`); what crosses the outlet's floor faces is counted as
discharged.  Where the top surface is steeper than the mixture's mean repose
angle, grains roll down it with the fill's surface flow (given the mixture;
:mod:`.surface`): the same exchange, the same segregation, the static
surface eroded and rebuilt by the rolling grains, whose layers ``R_a`` are
part of the state.  Without a mixture (the Python API's ``mixture=None``)
material slides to the lower neighbour instead (:func:`~.kernels.slide`),
keeping its composition: no segregation.

The run ends at ``until`` (a duration, or the time the constant rate takes
to discharge a fraction of the fill); once the silo holds less than 1e-9 of
its fill, each step goes straight to its target.  Every step depends only on
the state and the target time, so pausing and resuming changes nothing.
"""

import math
import time

import numpy as np

from ...errors import (CheckpointError, ParameterError, SimulationError, check_finite,
                       check_positive, check_state, quote)
from ...physics.mixture import Mixture
from . import kernels as kn
from .axisymmetric import cylindrical_field, ring_areas
from .kinematic import floored_field, kinematic_field
from .loop import advance_discharge, surface_params

__all__ = ["Discharge", "RECORDS", "start_angle", "flow_regime", "STAGNANT"]

#: rows of the outlet record: the state at ``k until / RECORDS``, k = 0 .. RECORDS
RECORDS = 400


class Discharge:
    """A silo's deposit emptying through an outlet in its flat floor.

    Parameters
    ----------
    volume1, volume2 : array_like, shape (ny, nx)
        Each species' volume (per unit thickness) in each cell, row 0 at the
        floor.
    dx, dy : float
        The cells' width and height.
    outlet_width : float
        D, centred at ``outlet_x`` (default the middle of the floor); in a
        cylinder the outlet's diameter ``2 R_0``, on the axis.
    rate : float
        Q, volume per unit thickness and time through the outlet while
        material covers it.
    kinematic_b : float
        B of the kinematic model (a length).
    until : float
        The end of the run: the outlet record's rows fall at ``k until /
        records``.
    repose_angle : float or None
        Degrees: slides where the top surface is steeper (None: no slides);
        with a ``mixture``, the avalanches' start angle (None: the
        mixture's steepest repose angle, :func:`start_angle`).
    mixture : Mixture or None
        The fill's mixture: its surface flow runs on the free surface
        (:mod:`.surface`).  None: slides without segregation.
    surface_layer : float or None
        The static surface layer the exchange sees (default the mixture's
        grain size, as in a fill).
    small_angle : bool
        The paper's ``theta = dh/dx`` (as the fill's option).
    axisymmetric : bool
        A cylindrical silo: column i is the ring ``[i dx, (i + 1) dx]`` of
        radius, the volumes are the rings' (``2 pi r_i dx dy`` a cell), the
        field :func:`~.axisymmetric.cylindrical_field`, the slides
        :func:`~.kernels.slide_rings`, or the surface flow on rings
        (:mod:`.surface_rings`; ``R_a`` then thicknesses).
    floor_rows : array_like of int, optional
        Column i's floor is its horizontal face ``floor_rows[i]`` (the rows
        beneath are solid; default 0: the flat floor).  The kinematic model
        then runs above the floor with its flanks as walls
        (:func:`~.kinematic.floored_field`); the outlet's faces are the floor
        faces of the columns it spans.
    start : float
        The time the discharge starts at (a discharge that follows its fill
        in one run starts at the fill's end); ``until`` is a time on the
        same clock, the outlet record's times are counted from ``start``.
    cfl : float
        In (0, 0.5]: the share of a cell's volume moved in a step
        (:func:`~.kernels.stable_dt`).
    limiter : str
        One of :data:`~.kernels.LIMITERS` (default "mc", the monotonised
        central limiter: the sharpest layers of the TVD limiters tried but
        superbee, docs/model.md, section 5.4).
    records : int
        Rows of the outlet record, besides the start.
    grain_size, gamma : float
        d and gamma of the fill's mixture: the outputs are in grain units
        (lengths over d, times times gamma).

    Attributes
    ----------
    t, steps, wall_time
    m1, m2 : ndarray
        The volumes now.
    discharged1, discharged2 : float
        What has left through the outlet.
    field : KinematicField
    """

    def __init__(self, volume1, volume2, dx, dy, outlet_width, rate, kinematic_b, until,
                 outlet_x=None, repose_angle=None, cfl=0.4, limiter="mc",
                 records=RECORDS, grain_size=1.0, gamma=1.0, mixture=None, surface_layer=None,
                 small_angle=False, start=0.0, axisymmetric=False, floor_rows=None):
        self.m1 = np.array(volume1, dtype=float)
        self.m2 = np.array(volume2, dtype=float)
        if self.m1.ndim != 2 or self.m1.shape != self.m2.shape or min(self.m1.shape) < 1:
            raise ParameterError("volume1, volume2: must be two (ny, nx) arrays of one shape")
        self.ny, self.nx = self.m1.shape
        self.dx, self.dy = check_positive("dx", dx), check_positive("dy", dy)
        self.length = self.nx * self.dx
        self.height = self.ny * self.dy
        self.axisymmetric = bool(axisymmetric)
        if self.axisymmetric:
            self.areas = ring_areas(self.nx, self.dx)
            self.cap = np.ones((self.ny, 1)) * self.areas[None, :] * self.dy
            if outlet_x is not None and outlet_x != 0:
                raise ParameterError(f"outlet_x = {quote(outlet_x)}: a cylinder's outlet is on "
                                     "its axis")
            outlet_x = 0.5 * outlet_width
        else:
            self.areas = np.full(self.nx, self.dx)
            self.cap = np.full((self.ny, self.nx), self.dx * self.dy)
        self.krow = np.zeros(self.nx, dtype=np.int64)
        if floor_rows is not None:
            k = np.asarray(floor_rows)
            if k.shape != (self.nx,) or not np.all((k >= 0) & (k < self.ny)) or \
                    not np.all(k == np.round(k)) or self.axisymmetric:
                raise ParameterError(f"floor_rows: must be {self.nx} row indices in "
                                     f"[0, {self.ny}) (a 2-D cell's floor)")
            self.krow[:] = k.astype(np.int64)
            self.cap[np.arange(self.ny)[:, None] < self.krow[None, :]] = 0.0
            solid = self.cap == 0
            if np.any(self.m1[solid] != 0) or np.any(self.m2[solid] != 0):
                raise ParameterError("volume1, volume2: grains below the floor")
        self.base = self.krow * self.dy
        if not (np.all(np.isfinite(self.m1)) and np.all(np.isfinite(self.m2))) or \
                self.m1.min() < 0 or self.m2.min() < 0 or \
                np.any(self.m1 + self.m2 > self.cap * (1 + 1e-9)):
            raise ParameterError("volume1, volume2: must be finite, >= 0 and fit the cells")
        self.outlet_width = check_positive("outlet_width", outlet_width)
        self.outlet_x = 0.5 * self.length if outlet_x is None else check_finite("outlet_x",
                                                                                outlet_x)
        if self.axisymmetric and not self.outlet_width <= 2 * self.length * (1 + 1e-12):
            raise ParameterError(f"outlet_width = {quote(outlet_width)}: an outlet wider than "
                                 f"the cylinder (diameter {2 * self.length:g})")
        if not self.axisymmetric and not (0 <= self.outlet_x - self.outlet_width / 2 and
                self.outlet_x + self.outlet_width / 2 <= self.length * (1 + 1e-12)):
            raise ParameterError(f"outlet_x = {quote(outlet_x)}: the outlet must lie on the "
                                 f"floor [0, {self.length:g}]")
        self.rate = check_positive("rate", rate)
        self.kinematic_b = check_positive("kinematic_b", kinematic_b)
        self.start = check_finite("start", start)
        self.until = check_finite("until", until)
        if not self.until > self.start:
            raise ParameterError(f"until = {quote(until)}: must be after start = {start!r}")
        self.cfl = check_positive("cfl", cfl)
        if self.cfl > 0.5:
            raise ParameterError(f"cfl = {quote(cfl)}: must be <= 0.5")
        if limiter not in kn.LIMITERS:
            raise ParameterError(f"limiter = {quote(limiter)}: one of {', '.join(kn.LIMITERS)}")
        self.limiter = limiter
        if mixture is not None and not isinstance(mixture, Mixture):
            raise ParameterError(f"mixture = {mixture!r}: must be a fipy_granular.Mixture or None")
        self.mixture = mixture
        if mixture is not None and repose_angle is None:
            repose_angle = start_angle(mixture)
        self.repose_angle = None if repose_angle is None else check_finite("repose_angle",
                                                                           repose_angle)
        if self.repose_angle is not None and not 0 < self.repose_angle < 90:
            raise ParameterError(f"repose_angle = {quote(repose_angle)}: must lie in (0, 90) "
                                 "degrees")
        if mixture is not None:
            layer = (mixture.grain_size if surface_layer is None
                     else check_positive("surface_layer", surface_layer))
            self.surface_layer = layer
            # the layer's volume per column (2-D), its thickness on rings
            self._table, self._sp = surface_params(
                mixture, layer if self.axisymmetric else layer * dx, small_angle)
        else:
            self.surface_layer = None
            self._table, self._sp = surface_params()
        self.R1 = np.zeros(self.nx)
        self.R2 = np.zeros(self.nx)
        self._tan = -1.0 if repose_angle is None else math.tan(math.radians(repose_angle))
        self.grain_size = check_positive("grain_size", grain_size)
        self.gamma = check_positive("gamma", gamma)
        span = 2 * self.length if self.axisymmetric else self.length
        self.flow = "plug" if self.outlet_width >= span * (1 - 1e-12) else "funnel"
        if self.axisymmetric:
            self.field = cylindrical_field(self.nx, self.dx, self.ny, self.dy, self.kinematic_b,
                                           0.5 * self.outlet_width, self.rate)
        elif np.any(self.krow > 0):
            self.field = floored_field(self.nx, self.dx, self.ny, self.dy, self.kinematic_b,
                                       self.krow, self.outlet_x, self.outlet_width, self.rate)
            self.flow = flow_regime(self.field, self.cap, self.m1 + self.m2)
        else:
            self.field = kinematic_field(self.nx, self.dx, self.ny, self.dy, self.kinematic_b,
                                         self.outlet_x, self.outlet_width, self.rate)
        self.dt = kn.stable_dt(self.field.U, self.field.W, self.cap, self.cfl)
        self.filled = (float(self.m1.sum()), float(self.m2.sum()))
        if not sum(self.filled) > 0:
            raise ParameterError("volume1, volume2: the silo is empty")
        self.records = np.zeros((int(records) + 1, 4))
        self._out = np.zeros(2)
        self._recorded = np.zeros(1, dtype=np.int64)
        self.t = self.start
        self.steps = 0
        self.wall_time = 0.0
        self.records[0] = (self.start, 0.0, 0.0, kn.outlet_composition(
            self.m1, self.m2, self.field.W, self.krow))
        self._recorded[0] = 1

    # ------------------------------------------------------------------ views
    @property
    def discharged1(self):
        return float(self._out[0])

    @property
    def discharged2(self):
        return float(self._out[1])

    @property
    def cells(self):
        """Cells a step updates (the whole grid)."""
        return self.nx * self.ny

    @property
    def x(self):
        return (np.arange(self.nx) + 0.5) * self.dx

    @property
    def y(self):
        return (np.arange(self.ny) + 0.5) * self.dy

    @property
    def fill(self):
        """The occupied fraction of each cell, (ny, nx) (NaN below a floor)."""
        with np.errstate(invalid="ignore", divide="ignore"):  # NaN below a floor
            return np.where(self.cap > 0, (self.m1 + self.m2) / self.cap, np.nan)

    @property
    def phi1(self):
        """phi_1 of each cell (NaN where (almost) empty), (ny, nx)."""
        tot = self.m1 + self.m2
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(tot > 1e-9 * self.cap, self.m1 / np.where(tot > 0, tot, 1), np.nan)

    @property
    def h(self):
        """The top surface: each column's volume over dx (its fill packed from the floor)."""
        return (self.m1 + self.m2).sum(axis=0) / self.areas + self.base

    def outlet_phi1(self):
        """phi_1 of what leaves now (NaN when nothing covers the outlet)."""
        p = kn.outlet_composition(self.m1, self.m2, self.field.W, self.krow)
        return p if p >= 0 else math.nan

    def outlet_table(self):
        """The recorded rows ``(t, discharged1, discharged2, phi1_out)`` so far (phi NaN: none)."""
        rows = self.records[:int(self._recorded[0])].copy()
        rows[:, 0] -= self.start
        rows[rows[:, 3] < 0, 3] = np.nan
        return rows

    def remaining(self):
        """Each species in the silo: in its cells and rolling on its surface."""
        r1, r2 = self.rolling()
        return float(self.m1.sum() + r1), float(self.m2.sum() + r2)

    def rolling(self):
        """Each species rolling on the free surface (volume per unit thickness)."""
        if self.axisymmetric:  # thicknesses on rings
            return float((self.R1 * self.areas).sum()), float((self.R2 * self.areas).sum())
        return float(self.R1.sum() * self.dx), float(self.R2.sum() * self.dx)

    @property
    def discharged_fraction(self):
        return (self.discharged1 + self.discharged2) / sum(self.filled)

    def mass_balance(self):
        """Filled, remaining and discharged volume of each species, and the relative residual."""
        out = {}
        rem = self.remaining()
        for a in range(2):
            filled, gone = self.filled[a], float(self._out[a])
            scale = max(filled, 1e-300)
            out[f"species{a + 1}"] = dict(filled=filled, remaining=rem[a], discharged=gone,
                                          relative_residual=(filled - rem[a] - gone) / scale)
        return out

    def frame_datasets(self):
        """A frame of the ParaView series (:func:`.output.datasets`)."""
        from .output import datasets
        return datasets(self)

    # ------------------------------------------------------------------ state
    def state_spec(self):
        """What a checkpoint of this model holds: ``name -> (shape, kind, lo, hi)``."""
        return state_spec(self.nx, self.ny, self.records.shape[0] - 1)

    def state(self):
        """All that a checkpoint needs (arrays copied)."""
        return dict(m1=self.m1.copy(), m2=self.m2.copy(), R1=self.R1.copy(), R2=self.R2.copy(),
                    discharged=self._out.copy(), records=self.records.copy(),
                    recorded=int(self._recorded[0]), t=self.t, steps=self.steps)

    def restore(self, state):
        """Take a state from :meth:`state`; checked against :meth:`state_spec` and the books.

        Raises :class:`~fipy_granular.errors.CheckpointError` when the state does
        not fit this model or does not conserve what was filled.
        """
        check_state(state, self.state_spec())
        m1, m2, out, R1, R2 = (np.asarray(state[k], dtype=float)
                               for k in ("m1", "m2", "discharged", "R1", "R2"))
        if self.mixture is None and (np.any(R1 != 0) or np.any(R2 != 0)):
            raise CheckpointError("checkpoint: grains rolling in a discharge without surface "
                                  "flow")
        if min(m1.min(), m2.min()) < -1e-12 * self.cap.max():
            raise CheckpointError("checkpoint: negative cell volumes")
        if np.any(m1 + m2 > self.cap * (1 + 1e-9)):
            raise CheckpointError("checkpoint: cell volumes exceed the cells' volume")
        for a, m in enumerate((m1, m2)):
            rolling = ((R1, R2)[a] * self.areas).sum() if self.axisymmetric else \
                (R1, R2)[a].sum() * self.dx
            if abs(m.sum() + rolling + out[a] - self.filled[a]) > \
                    1e-9 * max(sum(self.filled), 1e-300):
                raise CheckpointError(f"checkpoint: species {a + 1} is not conserved (remaining "
                                      "plus discharged differs from this fill's volume)")
        n = int(state["recorded"])
        times = np.asarray(state["records"])[:n, 0]
        if n < 1 or np.any(np.diff(times) < 0) or times[-1] > float(state["t"]) + 1e-9:
            raise CheckpointError("checkpoint: the outlet record does not hang together")
        self.m1[...], self.m2[...] = m1, m2
        self.R1[...], self.R2[...] = R1, R2
        self._out[...] = out
        self.records[...] = state["records"]
        self._recorded[0] = n
        self.t = float(state["t"])
        self.steps = int(state["steps"])

    # ---------------------------------------------------------------- stepping
    def advance(self, t_end, max_steps=2**62):
        """Step until ``t_end`` (landing on it) or ``max_steps`` steps; returns the steps taken."""
        t_end = float(t_end)
        start = time.perf_counter()
        try:
            t, steps, status, where = advance_discharge(
                self.m1, self.m2, self.cap, self.field.U, self.field.W, self.dt, self.t, t_end,
                int(max_steps), self.steps, self._out, sum(self.filled), self.dx, self._tan,
                kn.LIMITERS[self.limiter], self.records, self._recorded, self.start,
                self.until, self.R1, self.R2, self._table, self._sp,
                self.areas if self.axisymmetric else np.zeros(0), self.krow, self.base)
        finally:
            self.wall_time += time.perf_counter() - start
        self.t = t
        self.steps += steps
        if status == kn.BROKEN and where >= self.nx * self.ny:
            raise SimulationError(f"the discharge's surface flow broke in column "
                                  f"{where - self.nx * self.ny} at t = {self.t:.6g} (step "
                                  f"{self.steps}): a rolling layer turned negative or the "
                                  "silo overflowed")
        if status == kn.BROKEN:
            j, i = divmod(where, self.nx)
            raise SimulationError(f"the discharge's state turned negative or overfilled in cell "
                                  f"(row {j}, column {i}) at t = {self.t:.6g} (step "
                                  f"{self.steps}): lower cfl (now {self.cfl:g})")
        return steps

    def run(self, until=None, every=None, progress=None):
        """Discharge until ``until`` (default the model's), frames every ``every``; returns
        self."""
        from ...run.drive import run_to
        return run_to(self, self.until if until is None else until, every, None, progress)


#: a cell of the bulk counts as stagnant where the downward speed is below this share of its
#: row's mean speed (:func:`flow_regime`)
STAGNANT = 0.01


def flow_regime(field, cap, held):
    """"mass" or "funnel": mass flow when no cell holding grains at the start is stagnant.

    A cell is stagnant when the kinematic field's downward speed at its
    centre is below :data:`STAGNANT` of the mean speed of its row's open
    cells (the rate through the row over its open width).  The kinematic
    model in a steep hopper spreads the outlet's draw over the whole section
    (mass flow); over a flat or shallow floor the corners barely move
    (funnel flow).
    """
    v = field.v
    is_open = cap > 0
    width = is_open.sum(axis=1) * field.dx
    flux = field.W[1:].sum(axis=1)
    mean = np.where(width > 0, flux / np.where(width > 0, width, 1.0), 0.0)
    stagnant = is_open & (held > 1e-9 * cap.max()) & (v < STAGNANT * mean[:, None])
    return "funnel" if stagnant.any() else "mass"


def start_angle(mixture):
    """Degrees: the avalanches' start angle of a mixture, its steepest repose angle.

    ``max(theta_11, theta_22, theta_12, theta_21)``: the generalised repose
    angles (eqs. theta1, theta2 of the paper) lie between them, so no static
    surface of any composition stands steeper in the canonical model.
    """
    return math.degrees(max(mixture.angles))


def state_spec(nx, ny, records=RECORDS):
    """The checkpoint spec of a discharge of an (ny, nx) deposit, without allocating it.

    Volumes may hold round-off below zero (a step accepts ``>= -1e-12`` of a
    cell's volume).
    """
    return dict(m1=((ny, nx), "f", None, None), m2=((ny, nx), "f", None, None),
                R1=((nx,), "f", -1e-12, None), R2=((nx,), "f", -1e-12, None),
                discharged=((2,), "f", 0.0, None), records=((records + 1, 4), "f", None, None),
                recorded=((), "i", 1, records + 1), t=((), "f", 0.0, None),
                steps=((), "i", 0, None))
