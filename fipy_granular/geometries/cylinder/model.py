"""Time-dependent filling of a cylindrical silo fed from a central spout (issue 9).

Model (axisymmetric; docs/model.md, section 5.2 for the steady state)
-------------------------------------------------------
A cylinder of wall radius ``r_w`` is fed on its axis through a spout of
radius ``r_s`` with volume rates ``Q_1, Q_2`` (volume per unit time).  The
static surface ``h(r, t)`` and the rolling thicknesses ``R_a(r, t)`` live on
``r_s <= r <= r_w``; the rolling grains go downhill at speed ``v`` (outwards
on a heap, inwards where the surface tilts the other way: the 2-D silo's
downhill upwinding, docs/model.md, section 6.3).  The volume of species a
rolling in the ring ``[r, r + dr]`` is ``2 pi r R_a dr``; its flux through
the circle of radius r is ``2 pi r u R_a`` (``u = +-v``), so the balance of
the ring (eq. dot_R) is

    dR_a/dt + (1/r) d(r u R_a)/dr = Gamma_a ,      dh/dt = -(Gamma_1 + Gamma_2)

(eq. dot_h), with ``Gamma = M(theta, phi) . (R_1, R_2 e^{-lambda R_1/R})``
the canonical exchange with percolation of :mod:`fipy_granular.physics.mixture`
unchanged (eqs. M, xi, canonical), a rate per unit area of the surface.  The
angle driving the exchange is the downhill one, upwinded (Rouy-Tourin) as in
:func:`fipy_granular.numerics.kernel.downhill_angle`.

Boundaries.  The spout is the heap's top: the region ``r < r_s`` below the
spout is not modelled, the feed ``Q_a`` enters the first ring (``r_s <= r <=
r_s + dr``) as a source ``Q_a / A_0`` (a divergence source, as for the 2-D
pour cell; as ``dr -> 0`` it is the influx ``2 pi r_s v R_a = Q_a`` through
the spout's rim).  Feeding a ring rather than spreading the feed over ``r <
r_s`` keeps the domain the steady theory's ``[r_s, r_w]`` and the rise rate
``w = (Q_1 + Q_2) / (pi (r_w^2 - r_s^2))``
(:func:`~fipy_granular.physics.steady_cylindrical.steady_fill_cylindrical`).  The wall
face ``r_w`` is closed: grains stop there, nothing leaves.

Spout radius.  ``R(r) = w (r_w^2 - r^2) / (2 v r)`` diverges as ``1/r`` at the
axis (the whole feed passes through an ever smaller circle), so the spout
must be finite; the default ``2 d`` (``d = v / gamma``), as the steady
profile's, keeps ``R(r_s)`` of the order of the 2-D cell's at the pour point
for the default feed and leaves the heap almost the whole cylinder.  The
default feed ``Q_1 = Q_2 = pi r_s v d`` is one grain layer ``J = v d`` per unit
length of the spout's rim, as the 2-D default.

Discretisation (:mod:`fipy_granular.numerics.rings`).  ``nr`` rings of
width ``dr = (r_w - r_s) / nr``, ring areas ``A_i = pi (r_{i+1/2}^2 -
r_{i-1/2}^2)``, face areas ``2 pi r_{i+1/2}``, first-order upwind fluxes.  The
deposit is the (r, z) section ``[r_s, r_w] x [0, H]`` with ``nz`` rows: cell
``(j, i)`` holds the true volume ``A_i dz``.  Its books are kept per unit area
of its ring (volume / ``A_i``, i.e. the 2-D bookkeeping of
:mod:`fipy_granular.numerics.deposit` with ``dx = 1``): exact per species, floor never
eroded, a surface layer of thickness ``surface_layer``; the public views
(``volume1``, ``volume2``, :meth:`CylindricalDeposit.totals`) are true
volumes.

Steps are those of the 2-D silo: convection CFL ``v dt/dr <= cfl``, exchange
rates ``max(gamma, |M_aa|) dt <= gamma_dt``, uphill motion ``gamma R dt/dr <=
cfl``; one step sequence (:func:`~fipy_granular.geometries.cylinder.model._begin_step`,
update, :func:`~fipy_granular.numerics.stepping.end_step`) for both
backends, which differ only in the update: compiled
(:func:`~fipy_granular.numerics.rings.update_surface`) or FiPy terms on a
``CylindricalGrid1D``
(:class:`~fipy_granular.numerics.fipy_rings.FipyCylindricalSurface`).
"""

import math
import time

import numpy as np

from ..._jit import njit
from ...config.base import HEIGHT, ROWS, SLOPE_CELLS, SURFACE_LAYER
from ...errors import ParameterError, check_flag, check_positive, quote
from ...numerics import rings as ck
from ...numerics import rings_flow as rf
from ...numerics.deposit import Deposit, exchange_all, surface_composition
from ...numerics.kernel import downhill_angle, exchange_rates, face_directions
from ...numerics.state import SurfaceOnDeposit, default_cells, default_rows, start_surface
from ...numerics.stepping import (BROKEN, FULL, OK, PAUSED, THETA_MAX, check_reference,
                                  check_stepping, end_step, fast_dt_rings, land_on, stable_dt)
from ...physics.flow import flow_law
from ...physics.mixture import Mixture
from . import flow as cf
from .sizes import check_feed, check_fill, check_section_memory, check_spout, default_height

__all__ = ["CylindricalSilo", "CylindricalDeposit", "fill_duration_cylindrical"]


@njit(cache=True)
def _begin_step(h, R1, R2, layer1, layer2, layert, vol1, vol2, tsum, cap, colvol, top,
               table, lam, dr, v, gamma, cfl, gamma_dt, dt_max, small_angle, layer_volume,
               t, t_end, theta, phi1, G1, G2, q1, q2, fast, cfl_uphill, Q1, Q2, face_area,
               area, work):
    """Everything of a step but the update (as :func:`fipy_granular.geometries.silo.model._begin_step`).

    The upwinded downhill angle (Rouy-Tourin, eq. dot_h), the surface
    composition, the exchange rates (eq. canonical with percolation), the
    stable step landing on ``t_end`` and the settling with the deposit.  The
    deposit's books are per unit area, so the proposed exchange of ring i is
    ``Gamma_a dt`` (a thickness).  On return ``G1, G2`` hold the rates
    actually carried out.  With ``fast`` the exchange is integrated exactly
    over the step (:func:`fipy_granular.numerics.rings.exact_exchange`)
    and the step is that of :func:`fipy_granular.numerics.stepping.fast_dt_rings`
    (``cfl`` the outflow limit, ``cfl_uphill`` the uphill one); without, the
    explicit rates and :func:`~fipy_granular.numerics.stepping.stable_dt`, bit
    for bit as before.  ``work`` is scratch of size ``2 (nr + 1)``.

    Returns
    -------
    (float, int)
        The step and the index of a column that overflowed (or -1).
    """
    n = h.shape[0]
    downhill_angle(h, dr, small_angle, theta)
    surface_composition(layer1, layer2, R1, R2, phi1)
    if fast:
        dt = land_on(t, min(fast_dt_rings(h, R1, R2, dr, v, gamma, cfl, cfl_uphill, face_area,
                                       area, small_angle), dt_max), t_end)
        ck.exact_exchange(h, theta, phi1, R1, R2, table, THETA_MAX, lam, dt, v, Q1, Q2,
                          face_area, area, work, q1, q2)
    else:
        fastest = exchange_rates(theta, phi1, R1, R2, table, THETA_MAX, lam, G1, G2)
        dt = land_on(t, min(stable_dt(R1, R2, dr, v, gamma, cfl, gamma_dt, fastest), dt_max),
                     t_end)
        for i in range(n):
            q1[i] = G1[i] * dt
            q2[i] = G2[i] * dt
    bad = exchange_all(q1, q2, t + dt, layer_volume, layer1, layer2, layert,
                       vol1, vol2, tsum, cap, colvol, top, G1, G2)
    for i in range(n):
        G1[i] = G1[i] / dt
        G2[i] = G2[i] / dt
    return dt, bad


@njit(cache=True)
def _advance(h, R1, R2, layer1, layer2, layert, vol1, vol2, tsum, cap, colvol, top,
            table, lam, dr, v, gamma, Q1, Q2, face_area, area, cfl, gamma_dt, dt_max,
            small_angle, layer_volume, t, t_end, max_steps, fast, cfl_uphill):
    """Compiled loop: step from t until t_end or max_steps; returns (t, steps, status, where).

    status 0: reached ``t_end``, 1: paused, 2: the deposit overflowed, 3: broken state.
    """
    n = h.shape[0]
    theta = np.empty(n)
    phi1 = np.empty(n)
    G1 = np.empty(n)
    G2 = np.empty(n)
    q1 = np.empty(n)
    q2 = np.empty(n)
    work = np.empty(2 * (n + 1))
    steps = 0
    while t < t_end and steps < max_steps:
        dt, bad = _begin_step(h, R1, R2, layer1, layer2, layert, vol1, vol2, tsum, cap, colvol,
                              top, table, lam, dr, v, gamma, cfl, gamma_dt, dt_max, small_angle,
                              layer_volume, t, t_end, theta, phi1, G1, G2, q1, q2, fast,
                              cfl_uphill, Q1, Q2, face_area, area, work)
        if bad >= 0:
            return t, steps, FULL, bad
        ck.update_surface(h, R1, R2, G1, G2, dt, v, Q1, Q2, face_area, area, work)
        t, bad = end_step(h, R1, R2, t, dt, t_end)
        steps += 1
        if bad >= 0:
            return t, steps, BROKEN, bad
    return t, steps, (OK if t >= t_end else PAUSED), -1


class CylindricalDeposit(Deposit):
    """The (r, z) section of a cylindrical silo's deposit; books per unit ring area.

    Parameters
    ----------
    spout_radius, radius : float
        The section spans ``[r_s, r_w]``.
    nr, nz : int
        Rings (matching the surface mesh) and rows.
    height : float
        Height H of the section.
    floor : array_like, optional
        Floor height at the ring centres (default flat).
    surface_layer : float
        Thickness of the surface layer.

    Attributes
    ----------
    area : ndarray
        Ring areas ``pi (r_{i+1/2}^2 - r_{i-1/2}^2)``; cell ``(j, i)`` has the
        volume ``area[i] dz``.
    vol1, vol2, tsum, colvol, layer1, layer2, layert, cap
        The books, per unit area of the ring (thicknesses), as the 2-D
        :class:`~fipy_granular.numerics.deposit.Deposit` keeps them with ``dx = 1``.
    volume1, volume2 : ndarray, shape (nz, nr)
        True volumes of each species per cell, surface layer included.
    """

    def __init__(self, spout_radius, radius, nr, height, nz, floor=None, surface_layer=1.0):
        super().__init__(float(nr), nr, height, nz, floor=floor, surface_layer=surface_layer)
        self.spout_radius = float(spout_radius)
        self.radius = float(radius)
        self.dr = (self.radius - self.spout_radius) / self.nx
        self.nr, self.nz = self.nx, self.ny
        self.dz = self.dy
        self.faces, _, self.area = ck.ring_geometry(self.spout_radius, self.dr, self.nr)

    @property
    def r(self):
        """Ring centres."""
        return 0.5 * (self.faces[1:] + self.faces[:-1])

    x = r

    #: the horizontal coordinate of the section (:meth:`column_of`)
    coordinate = "r"

    @property
    def span(self):
        """``(r_s, r_w)``: the radii the section spans."""
        return self.spout_radius, self.radius

    @property
    def _column_width(self):
        return self.dr

    @property
    def z(self):
        return self.y

    def fields(self, names=None):
        """``phi1, phi2, fill, t_laid, volume1, volume2, floor``, (nz, nr) arrays, true volumes."""
        out = super().fields(names)
        out["volume1"] = out["volume1"] * self.area[None, :]
        out["volume2"] = out["volume2"] * self.area[None, :]
        return out

    @property
    def volume1(self):
        return self._merged()[0] * self.area[None, :]

    @property
    def volume2(self):
        return self._merged()[1] * self.area[None, :]

    def totals(self):
        """True volume of each species in the deposit (stack and surface layer)."""
        a = self.area
        return (float((self.vol1 * a).sum() + (self.layer1 * a).sum()),
                float((self.vol2 * a).sum() + (self.layer2 * a).sum()))

    @property
    def mesh(self):
        """The section as a FiPy ``CylindricalGrid2D`` (cell k = row k // nr, ring k % nr)."""
        if self._mesh is None:
            from fipy import CylindricalGrid2D
            self._mesh = CylindricalGrid2D(dr=self.dr, dz=self.dz, nr=self.nr, nz=self.nz,
                                           origin=((self.spout_radius,), (0.0,)))
        return self._mesh


def fill_duration_cylindrical(mixture, radius, rise, feed, spout_radius=None):
    """Time to pour until the surface has risen ``rise`` over a cone resting on the wall's foot.

    The cone at the mean repose angle ``(theta11 + theta22) / 2`` rising from
    the foot of the wall to the spout holds ``2 pi tan(theta) (r_w^3/6 - r_w
    r_s^2/2 + r_s^3/3)``; add ``rise pi (r_w^2 - r_s^2)`` and divide by ``Q_1 +
    Q_2``.  Approximate (the real heap is not straight); for an empty flat silo.  The
    arguments are checked as ``fg.CylindricalSilo`` checks them (:func:`.sizes.check_fill`).
    """
    rw, rise, rs, Q = check_fill(mixture, radius, rise, feed, spout_radius)
    t11, t22, _, _ = mixture.angles
    cone = 2 * math.pi * math.tan(0.5 * (t11 + t22)) * (rw**3 / 6 - rw * rs**2 / 2 + rs**3 / 3)
    return (cone + rise * math.pi * (rw - rs) * (rw + rs)) / Q


class CylindricalSilo(SurfaceOnDeposit):
    """A cylindrical silo filled with a mixture from a spout on its axis.

    Parameters
    ----------
    mixture : Mixture
    radius : float
        Wall radius ``r_w``, 1 to 1e6 grain sizes: every argument has its config key's
        range (:class:`fipy_granular.config.base.Range`, in the mixture's units).
    nr : int, optional
        Rings of ``[r_s, r_w]`` (surface mesh and deposit columns); default 2 per
        grain size of the wall radius, ``ceil(2 r_w / d)``, so ``dr <= d/2``
        (:func:`~fipy_granular.numerics.state.default_cells`, the configs' rule).
    height : float, optional
        Height H of the (r, z) section kept as the deposit; default room for a rise of
        50 d over the cone, the configs' rule (:func:`.sizes.default_height`).
    nz : int, optional
        Rows of the deposit section; default 2 per grain size, ``ceil(2 H / d)``.
    feed : (float, float), optional
        Volume rates ``(Q_1, Q_2)`` through the spout (volume per unit time);
        default ``pi r_s v d`` each (one grain layer per unit rim length).
    spout_radius : float, optional
        ``r_s``; default ``2 d`` (``R ~ 1/r`` diverges at the axis).
    initial : {"empty", "heap"} or array_like
        Empty silo, a cone at ``heap_angle`` from the wall's foot up to the
        spout, or a profile h_0(r) at the ring centres; an initial heap has the
        feed composition.
    heap_angle : float, optional
        Degrees; default the mean of the two pure repose angles.
    surface_layer : float, optional
        Thickness of the static surface layer the exchange sees; default ``d``.
    small_angle : bool
        ``theta = -dh/dr`` instead of its arctan.
    floor : array_like or callable, optional
        Floor height at the ring centres (or a function of r); default flat.
    backend : {"numba", "fipy"}
    cfl, gamma_dt, dt_max : float
        Step control of ``stepping="reference"`` as :class:`~fipy_granular.geometries.silo.model.Silo`
        (``cfl <= 0.5``).
    stepping : {"fast", "reference"}
        ``"fast"`` (default, as the 2-D silo): the exchange integrated exactly
        over a step, the step limited by each ring's outflow (``fast_cfl``) and
        the uphill motion of the surface (``fast_uphill``), both in (0, 1]
        (:func:`fipy_granular.numerics.stepping.fast_dt_rings`).  ``"reference"``: the
        explicit scheme.  Both have the same steady states.
    flow : FlowLaw, optional
        The flow law (:class:`fipy_granular.physics.flow.FlowLaw`), or its keywords
        ``law``, ``exchange_depth``, ``shear_rate``, ``stop_angle``, as
        :class:`~fipy_granular.geometries.silo.model.Silo` (docs/model.md, section 6.10);
        default the paper's thin law, whose code paths are kept bit for bit.
        Finite-rate percolation and hysteresis (``percolation_speed``, ``start_angle``;
        sections 6.10.1-3) are given through ``flow=FlowLaw(...)``, as on ``Silo``; their
        per-ring state is ``silo.P1`` and ``silo.flowing`` (numba backend only).
    """

    def __init__(self, mixture, radius, nr=None, height=None, nz=None, feed=None,
                 spout_radius=None,
                 initial="empty", heap_angle=None, surface_layer=None, small_angle=False,
                 floor=None, backend="numba", cfl=0.2, gamma_dt=0.1, dt_max=None,
                 stepping="fast", fast_cfl=1.0, fast_uphill=0.8, flow=None, law=None,
                 exchange_depth=None, shear_rate=None, stop_angle=None):
        if not isinstance(mixture, Mixture):
            raise ParameterError(f"mixture = {quote(mixture)}: must be a fipy_granular.Mixture")
        self.mixture = mixture
        d = mixture.grain_size
        # the configs' ranges (Range), one rule with fill_duration_cylindrical (.sizes)
        self.radius, self.spout_radius = check_spout(mixture, radius, spout_radius)
        if feed is None:
            q = math.pi * self.spout_radius * mixture.v * d
            feed = (q, q)
        Q1, Q2 = check_feed(mixture, feed)
        self.feed = (Q1, Q2)
        self.nr = SLOPE_CELLS.check("nr", default_cells(self.radius, d) if nr is None else nr)
        self.dr = (self.radius - self.spout_radius) / self.nr
        self.faces, self.face_area, self.area = ck.ring_geometry(self.spout_radius, self.dr,
                                                                 self.nr)
        self.r = 0.5 * (self.faces[1:] + self.faces[:-1])
        b, h0, self.heap_angle = start_surface(mixture, self.r, self.radius - self.r, floor,
                                               initial, heap_angle)
        self.height = HEIGHT.check("height", default_height(
            mixture, self.radius, self.spout_radius, self.r, self.area, b, h0, self.feed)
            if height is None else height, mixture)
        self.nz = ROWS.check("nz", default_rows(self.height, d, self.nr) if nz is None else nz)
        check_section_memory(self, dict(radius=radius, nr=nr, height=height, nz=nz))
        self.small_angle = check_flag("small_angle", small_angle)
        self.cfl, self.gamma_dt = check_reference(cfl, gamma_dt)
        self.dt_max = math.inf if dt_max is None else check_positive("dt_max", dt_max)
        self.stepping, self.fast_cfl, self.fast_uphill = check_stepping(
            stepping, fast_cfl, fast_uphill)
        self._fast = stepping == "fast"
        self._cfl = self.fast_cfl if self._fast else self.cfl
        if backend not in ("numba", "fipy"):
            raise ParameterError(f"backend = {quote(backend)}: must be 'numba' or 'fipy'")
        self.backend = backend
        self.flow = flow_law(flow, law, exchange_depth, shear_rate,
                             stop_angle).for_mixture(mixture)
        if self.flow.thick and backend == "fipy":
            raise ParameterError("law = 'thick': the FiPy backend has the thin law only; use "
                                 "backend='numba'")
        if backend == "fipy":  # as the 2-D silo's: no percolation_speed, no start_angle
            self.flow.refuse_unsupported("the FiPy backend (use backend='numba')")
        self._fl = cf.flow_params(self.flow, self.feed, self.spout_radius, mixture.v)
        self.surface_layer = (d if surface_layer is None
                              else SURFACE_LAYER.check("surface_layer", surface_layer, mixture))
        self.deposit = CylindricalDeposit(self.spout_radius, self.radius, self.nr, self.height,
                                          self.nz, floor=b, surface_layer=self.surface_layer)
        phi_feed = Q1 / (Q1 + Q2)
        if np.max(h0) >= self.height:
            raise ParameterError(f"height = {self.height!r}: below the initial surface "
                                 f"({np.max(h0):.4g})")
        self.deposit.lay_initial(h0 - b, phi_feed)
        self._start()
        self._start_flow_state()

    def _start_flow_state(self):
        """The flow law's per-ring state (docs/model.md, sections 6.10.1-3), as the 2-D
        silo's: ``P1`` the percolated small grains (a thickness, none yet), ``flowing``
        (every ring static at the start).  Only those the law uses are checkpointed
        (:attr:`~fipy_granular.physics.flow.FlowLaw.cell_states`)."""
        self.P1 = np.zeros(self.nr)
        self.flowing = np.zeros(self.nr)
        self._cell_states = {name: getattr(self, name) for name in self.flow.cell_states}

    # ------------------------------------------------------------------ state
    _cell_name = "ring"

    @property
    def _spacing(self):
        return self.dr

    def frame_datasets(self):
        """A frame of the ParaView series (:func:`.output.datasets`)."""
        from .output import datasets
        return datasets(self)

    def _poured(self):
        return (self.feed[0] * self.t, self.feed[1] * self.t)

    def _rolling(self, R):
        return float((R * self.area).sum())

    @property
    def rise_rate(self):
        """``w = (Q_1 + Q_2) / (pi (r_w^2 - r_s^2))``, the steady rise of the surface."""
        return sum(self.feed) / (math.pi * (self.radius - self.spout_radius)
                                 * (self.radius + self.spout_radius))

    def radial_flux(self):
        """Volume flux ``2 pi r u R_a`` of each species through the nr+1 faces, outward > 0."""
        F1, F2 = np.empty(self.nr + 1), np.empty(self.nr + 1)
        if self.flow.is_paper:
            ck.radial_fluxes(self.h, self.R1, self.R2, self.face_area, self.mixture.v, F1, F2)
        else:  # the flow law's mean speed (docs/model.md, section 6.10)
            rf.radial_fluxes_flow(self.h, self.R1, self.R2, self.face_area, self.mixture.v,
                                  self.flow.thick, self.flow.shear_rate, F1, F2)
        return -F1, -F2

    # ---------------------------------------------------------------- stepping
    def advance(self, t_end, max_steps=2**62):
        """Step until ``t_end`` (or ``max_steps`` steps); returns the steps taken."""
        t_end = float(t_end)
        start = time.perf_counter()
        try:
            if self.backend == "numba":
                taken = self._advance_numba(t_end, max_steps)
            else:
                taken = self._advance_fipy(t_end, max_steps)
        finally:
            self.wall_time += time.perf_counter() - start
        return taken

    def _advance_numba(self, t_end, max_steps):
        d, mix = self.deposit, self.mixture
        extra = () if self.flow.is_paper else (self._fl, self.P1, self.flowing)
        t, steps, status, where = (_advance if self.flow.is_paper else cf.advance_flow)(
            self.h, self.R1, self.R2, *d.arrays(), self._table, mix.lam, self.dr, mix.v,
            mix.gamma, self.feed[0], self.feed[1], self.face_area, self.area, self._cfl,
            self.gamma_dt, self.dt_max, self.small_angle, d.layer_volume, self.t, t_end,
            max_steps, self._fast, self.fast_uphill, *extra)
        self.t = t
        self.steps += steps
        self._raise_on(status, where)
        return steps

    def _advance_fipy(self, t_end, max_steps):
        from ...numerics.fipy_rings import FipyCylindricalSurface
        if self._fipy is None:
            self._fipy = FipyCylindricalSurface(self.nr, self.dr, self.spout_radius,
                                                self.mixture.v, self.feed[0], self.feed[1],
                                                self.area[0], self.h, self.R1, self.R2)
        fs, d, mix, n = self._fipy, self.deposit, self.mixture, self.nr
        theta, phi1, G1, G2, q1, q2 = (np.empty(n) for _ in range(6))
        dirs = np.empty(n + 1)
        work = np.empty(2 * (n + 1))
        stops = np.empty(n)
        begin, extra, state = ((_begin_step, (), ()) if self.flow.is_paper
                               else (cf.begin_step_flow, (self._fl,),
                                     (self.P1, self.flowing, stops)))
        steps = 0
        while self.t < t_end and steps < max_steps:
            dt, bad = begin(self.h, self.R1, self.R2, *d.arrays(), self._table, mix.lam,
                            self.dr, mix.v, mix.gamma, self._cfl, self.gamma_dt, self.dt_max,
                            self.small_angle, d.layer_volume, self.t, t_end, theta, phi1, G1,
                            G2, q1, q2, self._fast, self.fast_uphill, self.feed[0],
                            self.feed[1], self.face_area, self.area, *extra, work, *state)
            if bad >= 0:
                self._raise_on(FULL, bad)
            face_directions(self.h, dirs)
            fs.step(dirs, G1, G2, dt)
            self.h[...], self.R1[...], self.R2[...] = fs.values()
            self.t, bad = end_step(self.h, self.R1, self.R2, self.t, dt, t_end)
            self.steps += 1
            steps += 1
            if bad >= 0:
                self._raise_on(BROKEN, bad)
        return steps
