"""Time-dependent filling of a 2-D silo: the loop that owns time.

Each step (explicit; docs/model.md, section 6):

1. the surface flow turns (h, R_1, R_2) and the surface composition phi into
   exchange rates ``Gamma_a`` (:mod:`fipy_granular.numerics.kernel`);
2. the deposit settles what can be laid or picked up in each column
   (:mod:`fipy_granular.numerics.deposit`);
3. the surface flow advances R_1, R_2 (convection downhill, exchange, influx
   at the pour point) and h by the settled exchange.

Two steppings share this sequence and differ only in how step 1 turns rates
into the volumes of step 2, and in the step size:

- ``stepping="reference"`` (the scheme as it was, bit for bit): explicit
  rates, ``q = Gamma dt``; the step obeys the convection CFL number, the
  exchange rates (``rate dt <= gamma_dt``, rate at least gamma) and the
  uphill motion of the surface
  (:func:`~fipy_granular.numerics.stepping.stable_dt`).
- ``stepping="fast"`` (default): the exchange is integrated exactly over the
  step with theta, phi and the percolation screening frozen and the
  convection a constant source (exponential Euler,
  :func:`~fipy_granular.numerics.kernel.exact_exchange`), so no limit comes
  from the exchange rates and the steady states are those of the explicit
  scheme; the step obeys the outflow CFL ``v n dt/dx <= fast_cfl <= 1`` (n
  outflow faces of a cell) and the uphill motion of the surface
  ``gamma R cos^2(theta) dt/dx <= fast_uphill``
  (:func:`~fipy_granular.numerics.stepping.fast_dt`).

Either way the step lands exactly on the times at which output is due.  Steps 1 and 2
and the step size are one compiled function (``_begin_step``) that both backends call;
they differ only in step 3: ``backend="numba"`` runs the whole loop compiled
(:func:`~fipy_granular.numerics.kernel.update_surface`); ``backend="fipy"`` advances the
conservation laws with FiPy terms (:class:`~fipy_granular.numerics.fipy_flow.FipySurface`)
- the same discretisation, one solve per variable and step, for reference and tests.

:meth:`Silo.advance` only evolves the state to a given time; output times, writers,
checkpoints and stops belong to the :class:`~fipy_granular.run.controller.Controller`.
"""

import math
import time

import numpy as np

from ..._jit import njit
from ...config.base import HEIGHT, LENGTH, ROWS, SLOPE_CELLS, SURFACE_LAYER, check_feed_rates
from ...errors import ParameterError, check_flag, check_positive
from ...numerics.deposit import Deposit, exchange_all, layer_composition
from ...numerics.flow_state import hysteresis_stops, percolation_relax, percolation_transport
from ...numerics.kernel import (angle_and_fast_limit, downhill_angle, exact_exchange,
                                exact_exchange_flow, exchange_rates, exchange_rates_flow,
                                face_directions, update_surface, update_surface_flow)
from ...numerics.state import SurfaceOnDeposit, default_cells, default_rows, start_surface
from ...numerics.stepping import (BROKEN, FULL, OK, PAUSED, THETA_MAX, check_reference,
                                  check_stepping, end_step, flow_fast_dt,
                                  flow_stable_dt, land_on, pour_speed, stable_dt)
from ...physics.feed import Constant, Sine, Table, as_schedule
from ...physics.flow import flow_law
from ...physics.mixture import Mixture
from .fill import check_deposit_memory, default_height, fill_duration

__all__ = ["Silo", "fill_duration"]
#: kinds of a feed piece in the compiled loop (see :func:`_step_rates`)
FEED_CONSTANT, FEED_LINEAR, FEED_SINE = 0, 1, 2


@njit(cache=True)
def _step_rates(fp, t, dt, J):
    """The influx poured over the step ``[t, t + dt]``: the schedule's exact mean over it.

    ``fp = (kind, a1, a2, b1, b2, t_ref, amplitude, omega, phase)`` describes
    the feed between two breakpoints: constant ``J_a = a_a``; linear
    ``J_a = a_a + b_a (t - t_ref)`` (its mean is its value at mid-step); sine
    ``J_a = a_a (1 + amplitude sin(omega t + phase))``, whose mean over the
    step is ``a_a (1 + amplitude sin(omega t_mid + phase) sinc(omega dt/2))``.
    So ``J dt`` is the exact integral of the schedule over the step (the
    mass balance holds to round-off) and the influx is second order in dt.
    """
    kind = int(fp[0])
    if kind == 0:
        J[0] = fp[1]
        J[1] = fp[2]
    elif kind == 1:
        tm = t + 0.5 * dt - fp[5]
        J[0] = fp[1] + fp[3] * tm
        J[1] = fp[2] + fp[4] * tm
    else:
        half = 0.5 * fp[7] * dt
        sinc = math.sin(half) / half if half > 1e-8 else 1.0 - half * half / 6.0
        m = 1.0 + fp[6] * math.sin(fp[7] * (t + 0.5 * dt) + fp[8]) * sinc
        J[0] = fp[1] * m
        J[1] = fp[2] * m


@njit(cache=True)
def _begin_step(h, R1, R2, layer1, layer2, layert, vol1, vol2, tsum, cap, colvol, top,
                table, lam, dx, v, gamma, cfl, gamma_dt, dt_max, small_angle, layer_volume,
                t, t_end, theta, phi1, G1, G2, q1, q2, fast, cfl_uphill, fp, J, fl, work,
                P1, flowing, stops, surface_depth):
    """Everything of a step but the update: angle, composition, rates, step size, settling.

    The one step sequence of both backends (they differ only in the update
    that follows): the upwinded downhill angle, the surface composition the
    exchange sees, the exchange rates ``Gamma_a`` (eq. canonical with
    percolation), the stable step landing on ``t_end``, and the settling of
    the exchanged volumes with the deposit (which may lay or pick up less
    than proposed).  On return ``G1, G2`` hold the rates actually carried out.
    With ``fast`` the volumes are those of the exchange integrated exactly
    over the step (:func:`~fipy_granular.numerics.kernel.exact_exchange`) and
    the step that of :func:`~fipy_granular.numerics.stepping.fast_dt` (``cfl``
    is then the outflow CFL, ``cfl_uphill`` the uphill limit; ``gamma_dt``
    is not used); without, the explicit rates and the step of
    :func:`~fipy_granular.numerics.stepping.stable_dt`, bit for bit as before.
    The influx of the step is written into ``J`` (:func:`_step_rates` of the
    feed piece ``fp``; it does not change the step size).  ``fl`` is the flow
    law (:meth:`Silo._flow_params`: on, thick, shear rate, exchange depth,
    stop angle in radians, floor speed, percolation speed, start angle in
    radians); off (the paper's law) takes the code paths above bit for bit,
    on those of docs/model.md, section 6.10 (``work``: scratch of size
    ``2 (n + 1)``).  With a percolation speed the screening reads ``P1``
    (section 6.10.1), with a start angle each cell's state ``flowing`` is
    updated and sets its stopping angle in ``stops`` (section 6.10.2).

    Returns
    -------
    (float, int)
        The step ``dt`` and the index of a column that overflowed the silo
        (or -1).
    """
    n = h.shape[0]
    paper_fast = fast and fl[0] == 0.0
    limit = 0.0
    if paper_fast:  # the angle and the step's limit in one pass (the same bits)
        limit = angle_and_fast_limit(h, R1, R2, dx, v, gamma, cfl, cfl_uphill, small_angle,
                                     theta)
    else:
        downhill_angle(h, dx, small_angle, theta)
    layer_composition(layer1, layer2, vol1, vol2, top, surface_depth, R1, R2, phi1)
    if fl[0] != 0.0:
        thick = fl[1] != 0.0
        screen = P1 if fl[6] > 0.0 else R1  # R1: the paper's instant screening, same bits
        if fl[7] >= 0.0:
            hysteresis_stops(theta, flowing, fl[4], fl[7], stops)
        else:
            stops[:] = fl[4]
        if fast:
            dt = land_on(t, min(flow_fast_dt(h, R1, R2, dx, v, gamma, cfl, cfl_uphill,
                                             small_angle, thick, fl[2], fl[5]), dt_max), t_end)
            _step_rates(fp, t, dt, J)
            exact_exchange_flow(h, theta, phi1, R1, R2, table, THETA_MAX, lam, dt, dx, v, J[0],
                                J[1], thick, fl[2], fl[3], fl[4], gamma, work, q1, q2, screen,
                                stops)
        else:
            fastest = exchange_rates_flow(theta, phi1, R1, R2, table, THETA_MAX, lam, fl[3],
                                          fl[4], gamma, G1, G2, screen, stops)
            dt = land_on(t, min(flow_stable_dt(R1, R2, dx, v, gamma, cfl, gamma_dt, fastest,
                                               thick, fl[2], fl[5]), dt_max), t_end)
            _step_rates(fp, t, dt, J)
            for i in range(n):
                q1[i] = G1[i] * dt * dx
                q2[i] = G2[i] * dt * dx
    elif paper_fast:
        dt = land_on(t, min(limit, dt_max), t_end)
        _step_rates(fp, t, dt, J)
        exact_exchange(h, theta, phi1, R1, R2, table, THETA_MAX, lam, dt, dx, v, J[0], J[1],
                       q1, q2)
    else:
        fastest = exchange_rates(theta, phi1, R1, R2, table, THETA_MAX, lam, G1, G2)
        dt = land_on(t, min(stable_dt(R1, R2, dx, v, gamma, cfl, gamma_dt, fastest), dt_max),
                     t_end)
        _step_rates(fp, t, dt, J)
        for i in range(n):
            q1[i] = G1[i] * dt * dx
            q2[i] = G2[i] * dt * dx
    bad = exchange_all(q1, q2, t + dt, layer_volume, layer1, layer2, layert,
                       vol1, vol2, tsum, cap, colvol, top, G1, G2)
    for i in range(n):
        G1[i] = G1[i] / (dt * dx)
        G2[i] = G2[i] / (dt * dx)
    return dt, bad


@njit(cache=True)
def _advance(h, R1, R2, layer1, layer2, layert, vol1, vol2, tsum, cap, colvol, top,
             table, lam, dx, v, gamma, fp, cfl, gamma_dt, dt_max, small_angle,
             layer_volume, t, t_end, max_steps, fast, cfl_uphill, fl, P1, flowing,
             surface_depth):
    """Compiled loop: step from t until t_end or max_steps; returns (t, steps, status, where).

    ``fp`` is the feed between t and t_end (no breakpoint inside;
    :func:`_step_rates`).
    """
    n = h.shape[0]
    theta = np.empty(n)
    phi1 = np.empty(n)
    G1 = np.empty(n)
    G2 = np.empty(n)
    q1 = np.empty(n)
    q2 = np.empty(n)
    work = np.empty(2 * (n + 1))
    stops = np.empty(n)
    J = np.empty(2)
    steps = 0
    while t < t_end and steps < max_steps:
        dt, bad = _begin_step(h, R1, R2, layer1, layer2, layert, vol1, vol2, tsum, cap, colvol,
                              top, table, lam, dx, v, gamma, cfl, gamma_dt, dt_max, small_angle,
                              layer_volume, t, t_end, theta, phi1, G1, G2, q1, q2,
                              fast, cfl_uphill, fp, J, fl, work, P1, flowing, stops,
                              surface_depth)
        if bad >= 0:
            return t, steps, FULL, bad
        if fl[6] > 0.0:  # finite-rate percolation: P1 carried with the old h and R
            percolation_transport(h, R1, R2, P1, G1, dt, dx, v, fl[1] != 0.0, fl[2])
        if fl[1] != 0.0:
            update_surface_flow(h, R1, R2, G1, G2, dt, dx, v, J[0], J[1], True, fl[2], work)
        else:
            update_surface(h, R1, R2, G1, G2, dt, dx, v, J[0], J[1], work)
        if fl[6] > 0.0:
            percolation_relax(R1, R2, P1, fl[6], dt)
        t, bad = end_step(h, R1, R2, t, dt, t_end)
        steps += 1
        if bad >= 0:
            return t, steps, BROKEN, bad
    return t, steps, (OK if t >= t_end else PAUSED), -1


class Silo(SurfaceOnDeposit):
    """A 2-D silo (granular Hele-Shaw cell) being filled with a mixture.

    Parameters
    ----------
    mixture : Mixture
    length : float
        Width L; grains are poured at x = L and roll towards the wall x = 0.
        1 to 1e6 grain sizes: every argument has its config key's range
        (:class:`fipy_granular.config.base.Range`, in the mixture's units).
    nx : int, optional
        Cells along the slope (surface mesh and deposit columns); default 2 per
        grain size, ``ceil(2 L / d)``
        (:func:`~fipy_granular.numerics.state.default_cells`, the configs' rule;
        README, "Grid").
    height : float, optional
        Height H of the cross-section kept as the deposit; default room for a rise of
        50 d over the heap, the configs' rule (:func:`.fill.default_height`).
    ny : int, optional
        Cell rows of the deposit mesh; default 2 per grain size, ``ceil(2 H / d)``.
    feed : (float, float) or schedule
        Influx ``(J_1, J_2)`` at the pour point, volume per unit time and
        cell width (``v R_a = J_a`` there; eq. dot_R's boundary), or a
        schedule of :mod:`fipy_granular.physics.feed` (:class:`~fipy_granular.physics.feed.Square`,
        :class:`~fipy_granular.physics.feed.Sine`, :class:`~fipy_granular.physics.feed.Table`;
        docs/model.md, section 3.1).  Steps land exactly
        on the schedule's breakpoints, and each step pours the schedule's
        exact integral over it (:func:`_step_rates`), so the feed is a
        function of t only and a resumed run takes the steps of an
        uninterrupted one.  ``silo.feed`` is the mean pair,
        ``silo.schedule`` the schedule.
    initial : {"empty", "heap"} or array_like
        Empty silo (flat or given floor), a heap at ``heap_angle`` rising
        from the wall's foot to the pour point, or a user profile h_0(x) at
        the cell centres.  An initial heap has the feed composition.
    heap_angle : float, optional
        Degrees; default the mean of the two pure repose angles.
    surface_layer : float, optional
        Thickness of the static surface layer whose composition the exchange
        sees; default one grain size ``v / gamma``.
    surface_renewal : {"mixed", "stacked"}
        How that layer is renewed (docs/model.md, section 6.11; default "mixed").
    small_angle : bool
        Use the paper's ``theta = dh/dx`` instead of ``arctan(dh/dx)``.
    floor : array_like or callable, optional
        Floor height at the cell centres (or a function of x); default flat.
    backend : {"numba", "fipy"}
    cfl, gamma_dt : float
        Step control of ``stepping="reference"``: ``v dt/dx <= cfl``,
        ``max(gamma, |M_aa|) dt <= gamma_dt``, ``gamma R dt/dx <= cfl``.
    dt_max : float, optional
        ``dt <= dt_max`` (both steppings).
    stepping : {"fast", "reference"}
        ``"fast"``: exact exchange over a step, steps limited by the
        outflow CFL and the uphill motion of the surface (about 4 to 10
        times longer steps); ``"reference"``: the explicit scheme as it was.
    fast_cfl, fast_uphill : float
        Step control of ``stepping="fast"``, both in (0, 1]: ``v n dt/dx
        <= fast_cfl`` with n the outflow faces of a cell holding grains (2
        at a peak of the surface: no cell sends out more than it holds), and
        ``gamma R cos^2(theta) dt/dx <= fast_uphill`` (the surface moves
        uphill at ``gamma R d(theta)/d(h_x)``, upwinded: stable up to 1;
        ``cos^2`` is 1 with ``small_angle``).
    flow : FlowLaw, optional
        The flow law (:class:`fipy_granular.physics.flow.FlowLaw`), or its
        keywords ``law``, ``exchange_depth``, ``shear_rate``, ``stop_angle``
        (docs/model.md, section 6.10); default the paper's thin law.  Finite-rate
        percolation and hysteresis (``percolation_speed``, ``start_angle``;
        sections 6.10.1-2) are given through ``flow=FlowLaw(...)``; their
        per-cell state is ``silo.P1`` and ``silo.flowing``.
    """

    def __init__(self, mixture, length, nx=None, height=None, ny=None, feed=(0.5, 0.5),
                 initial="empty",
                 heap_angle=None, surface_layer=None, small_angle=False, floor=None,
                 backend="numba", cfl=0.2, gamma_dt=0.1, dt_max=None, stepping="fast",
                 fast_cfl=1.0, fast_uphill=0.8, flow=None, law=None, exchange_depth=None,
                 shear_rate=None, stop_angle=None, surface_renewal="mixed"):
        if not isinstance(mixture, Mixture):
            raise ParameterError(f"mixture = {mixture!r}: must be a fipy_granular.Mixture")
        self.mixture = mixture
        # the configs' ranges (config/base.py: Range), in grain sizes d of the mixture
        self.length = LENGTH.check("length", length, mixture)
        self.nx = SLOPE_CELLS.check("nx", default_cells(self.length, mixture.grain_size)
                                    if nx is None else nx)
        self.schedule = check_feed_rates(feed, as_schedule(feed), mixture)  # v d of the mixture
        self.dx = self.length / self.nx
        self.x = (np.arange(self.nx) + 0.5) * self.dx
        b, h0, self.heap_angle = start_surface(mixture, self.x, self.x, floor, initial,
                                               heap_angle)
        self.height = HEIGHT.check("height", default_height(
            mixture, self.length, self.x, b, h0, self.schedule) if height is None else height,
            mixture)
        self.ny = ROWS.check("ny", default_rows(  # a stacked renewal reads rows: d/2 kept
            self.height, mixture.grain_size, None if surface_renewal == "stacked" else self.nx)
            if ny is None else ny)
        check_deposit_memory(self, dict(length=length, nx=nx, height=height, ny=ny))
        J1, J2 = self.feed = tuple(float(j) for j in self.schedule.mean())
        self.small_angle = check_flag("small_angle", small_angle)
        self.cfl, self.gamma_dt = check_reference(cfl, gamma_dt)
        self.dt_max = math.inf if dt_max is None else check_positive("dt_max", dt_max)
        self.stepping, self.fast_cfl, self.fast_uphill = check_stepping(
            stepping, fast_cfl, fast_uphill)
        self._fast = stepping == "fast"
        self._cfl = self.fast_cfl if self._fast else self.cfl
        if backend not in ("numba", "fipy"):
            raise ParameterError(f"backend = {backend!r}: must be 'numba' or 'fipy'")
        self.backend = backend
        self.flow = flow_law(flow, law, exchange_depth, shear_rate,
                             stop_angle).for_mixture(mixture)
        if self.flow.thick and backend == "fipy":
            raise ParameterError("law = 'thick': the FiPy backend has the thin law only; use "
                                 "backend='numba'")
        if backend == "fipy":
            self.flow.refuse_unsupported("the FiPy backend (use backend='numba')")
        self._fl = self._flow_params()
        self.surface_layer = (mixture.grain_size if surface_layer is None
                              else SURFACE_LAYER.check("surface_layer", surface_layer, mixture))
        self.deposit = Deposit(self.length, self.nx, self.height, self.ny, floor=b,
                               surface_layer=self.surface_layer,
                               surface_renewal=surface_renewal)
        phi_feed = J1 / (J1 + J2)
        if np.max(h0) >= self.height:
            raise ParameterError(f"height = {self.height!r}: below the initial surface "
                                 f"({np.max(h0):.4g})")
        self.deposit.lay_initial(h0 - b, phi_feed)
        self._start()
        self._start_flow_state()

    def _flow_params(self):
        """The flow law for the compiled step: ``(on, thick, shear rate, exchange depth,
        stop angle (radians, -1: none), floor speed, percolation speed (0: instant), start
        angle (radians, -1: none))``; ``on = 0`` for the paper's law."""
        fl = self.flow
        stop = -1.0 if fl.stop_angle is None else math.radians(fl.stop_angle)
        start = -1.0 if fl.start_angle is None else math.radians(fl.start_angle)
        floor = pour_speed(sum(self.feed), self.mixture.v, fl.thick, fl.shear_rate)
        speed = 0.0 if fl.percolation_speed is None else fl.percolation_speed
        return np.array([0.0 if fl.is_paper else 1.0, 1.0 if fl.thick else 0.0,
                         fl.shear_rate, fl.exchange_depth, stop, floor, speed, start])

    def _start_flow_state(self):
        """The flow law's per-cell state (docs/model.md, sections 6.10.1-2): ``P1`` the
        percolated small grains (none yet), ``flowing`` (every cell static at the start).
        Only those the law uses are checkpointed (:attr:`FlowLaw.cell_states`)."""
        self.P1 = np.zeros(self.nx)
        self.flowing = np.zeros(self.nx)
        self._cell_states = {name: getattr(self, name) for name in self.flow.cell_states}

    # ------------------------------------------------------------------ state
    _cell_name = "column"

    @property
    def _spacing(self):
        return self.dx

    def frame_datasets(self):
        """A frame of the ParaView series (:func:`.output.silo_datasets`)."""
        from .output import silo_datasets
        return silo_datasets(self)

    def _poured(self):
        return self.schedule.total(0.0, self.t)  # the schedule's exact integral

    def _rolling(self, R):
        return float(R.sum() * self.dx)

    @property
    def rise_rate(self):
        """``w = (J_1 + J_2) / L``, the steady rise of the surface (mean feed of a schedule)."""
        return sum(self.feed) / self.length

    # ---------------------------------------------------------------- stepping
    def advance(self, t_end, max_steps=2**62):
        """Step until ``t_end`` (or ``max_steps`` steps); returns the steps taken."""
        t_end = float(t_end)
        start = time.perf_counter()
        if self.backend == "numba":
            taken = self._advance_numba(t_end, max_steps)
        else:
            taken = self._advance_fipy(t_end, max_steps)
        self.wall_time += time.perf_counter() - start
        return taken

    def _piece(self, t, t_end):
        """``(b, fp)``: the end of the feed piece from t (next breakpoint or t_end) and its feed.

        A function of (t, t_end) only, so pausing anywhere does not change
        the steps.
        """
        sched = self.schedule
        if isinstance(sched, (Constant, Sine)):
            b = t_end
        else:
            span = t_end if not getattr(sched, "repeat", True) else min(t_end, t + sched.period)
            bps = [e for e in sched.breakpoints(t, span) if e < t_end]
            b = bps[0] if bps else t_end
        fp = np.zeros(9)
        if isinstance(sched, Sine):
            fp[:] = (FEED_SINE, sched.J1, sched.J2, 0, 0, 0, sched.amplitude, sched.omega,
                     2 * math.pi * sched.phase)
        elif isinstance(sched, Table) and sched.interpolation == "linear":
            # the segment's own row is the reference (value and time): the same whatever t
            # the piece starts from, so pausing inside a segment does not change a bit
            n, s = sched._split(0.5 * (t + b))
            if s >= sched.times[-1]:  # beyond the table: its last value
                fp[:3] = (FEED_CONSTANT, sched.J1s[-1], sched.J2s[-1])
            else:
                k = min(sched._row(s), sched.times.size - 2)
                h = sched.times[k + 1] - sched.times[k]
                slopes = tuple((j[k + 1] - j[k]) / h for j in (sched.J1s, sched.J2s))
                t_row = n * sched.period + sched.times[k]
                fp[:] = (FEED_LINEAR, sched.J1s[k], sched.J2s[k], slopes[0], slopes[1], t_row,
                         0, 0, 0)
        else:  # piecewise constant: the value inside the piece
            J1, J2 = sched.rates(0.5 * (t + b))
            fp[:3] = (FEED_CONSTANT, J1, J2)
        return b, fp

    def _advance_numba(self, t_end, max_steps):
        d = self.deposit
        mix = self.mixture
        taken = 0
        first = True  # the compiled loop is entered at least once: max_steps=0 compiles it
        while first or (self.t < t_end and taken < max_steps):
            first = False
            b, fp = self._piece(self.t, max(t_end, self.t))
            t, steps, status, where = _advance(
                self.h, self.R1, self.R2, *d.arrays(), self._table, mix.lam, self.dx, mix.v,
                mix.gamma, fp, self._cfl, self.gamma_dt, self.dt_max,
                self.small_angle, d.layer_volume, self.t, b, max_steps - taken, self._fast,
                self.fast_uphill, self._fl, self.P1, self.flowing, d.surface_depth)
            self.t = t
            self.steps += steps
            taken += steps
            self._raise_on(status, where)
        return taken

    def _advance_fipy(self, t_end, max_steps):
        from ...numerics.fipy_flow import FipySurface
        if self._fipy is None:
            self._fipy = FipySurface(self.nx, self.dx, self.mixture.v, self.feed[0],
                                     self.feed[1], self.h, self.R1, self.R2)
        fs, d, mix, n = self._fipy, self.deposit, self.mixture, self.nx
        theta, phi1, G1, G2, q1, q2 = (np.empty(n) for _ in range(6))
        dirs = np.empty(n + 1)
        work = np.empty(2 * (n + 1))
        stops = np.empty(n)
        J = np.empty(2)
        steps = 0
        while self.t < t_end and steps < max_steps:
            b, fp = self._piece(self.t, t_end)
            dt, bad = _begin_step(self.h, self.R1, self.R2, *d.arrays(), self._table, mix.lam,
                                  self.dx, mix.v, mix.gamma, self._cfl, self.gamma_dt,
                                  self.dt_max, self.small_angle, d.layer_volume, self.t, b,
                                  theta, phi1, G1, G2, q1, q2, self._fast, self.fast_uphill,
                                  fp, J, self._fl, work, self.P1, self.flowing, stops,
                                  d.surface_depth)
            if bad >= 0:
                self._raise_on(FULL, bad)
            # the step's influx: values of FipySurface's source array (no new expressions)
            fs.set_influx(J[0], J[1])
            face_directions(self.h, dirs)
            fs.step(dirs, G1, G2, dt)
            self.h[...], self.R1[...], self.R2[...] = fs.values()
            self.t, bad = end_step(self.h, self.R1, self.R2, self.t, dt, b)
            self.steps += 1
            steps += 1
            if bad >= 0:
                self._raise_on(BROKEN, bad)
        return steps
