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
the canonical exchange with percolation of :mod:`fipy_granular.mixture`
unchanged (eqs. M, xi, canonical), a rate per unit area of the surface.  The
angle driving the exchange is the downhill one, upwinded (Rouy-Tourin) as in
:func:`fipy_granular.surface.kernel.downhill_angle`.

Boundaries.  The spout is the heap's top: the region ``r < r_s`` below the
spout is not modelled, the feed ``Q_a`` enters the first ring (``r_s <= r <=
r_s + dr``) as a source ``Q_a / A_0`` (a divergence source, as for the 2-D
pour cell; as ``dr -> 0`` it is the influx ``2 pi r_s v R_a = Q_a`` through
the spout's rim).  Feeding a ring rather than spreading the feed over ``r <
r_s`` keeps the domain the steady theory's ``[r_s, r_w]`` and the rise rate
``w = (Q_1 + Q_2) / (pi (r_w^2 - r_s^2))``
(:func:`~fipy_granular.steady_cylindrical.steady_fill_cylindrical`).  The wall
face ``r_w`` is closed: grains stop there, nothing leaves.

Spout radius.  ``R(r) = w (r_w^2 - r^2) / (2 v r)`` diverges as ``1/r`` at the
axis (the whole feed passes through an ever smaller circle), so the spout
must be finite; the default ``2 d`` (``d = v / gamma``), as the steady
profile's, keeps ``R(r_s)`` of the order of the 2-D cell's at the pour point
for the default feed and leaves the heap almost the whole cylinder.  The
default feed ``Q_1 = Q_2 = pi r_s v d`` is one grain layer ``J = v d`` per unit
length of the spout's rim, as the 2-D default.

Discretisation (:mod:`fipy_granular.surface.cylindrical`).  ``nr`` rings of
width ``dr = (r_w - r_s) / nr``, ring areas ``A_i = pi (r_{i+1/2}^2 -
r_{i-1/2}^2)``, face areas ``2 pi r_{i+1/2}``, first-order upwind fluxes.  The
deposit is the (r, z) section ``[r_s, r_w] x [0, H]`` with ``nz`` rows: cell
``(j, i)`` holds the true volume ``A_i dz``.  Its books are kept per unit area
of its ring (volume / ``A_i``, i.e. the 2-D bookkeeping of
:mod:`fipy_granular.deposit` with ``dx = 1``): exact per species, floor never
eroded, a surface layer of thickness ``surface_layer``; the public views
(``volume1``, ``volume2``, :meth:`CylindricalDeposit.totals`) are true
volumes.

Steps are those of the 2-D silo: convection CFL ``v dt/dr <= cfl``, exchange
rates ``max(gamma, |M_aa|) dt <= gamma_dt``, uphill motion ``gamma R dt/dr <=
cfl``; one step sequence (:func:`~fipy_granular.surface.cylindrical.begin_step`,
update, :func:`~fipy_granular.surface.cylindrical.end_step`) for both
backends, which differ only in the update: compiled
(:func:`~fipy_granular.surface.cylindrical.update_surface`) or FiPy terms on a
``CylindricalGrid1D``
(:class:`~fipy_granular.surface.fipy_cylindrical.FipyCylindricalSurface`).
"""

import math
import time

import numpy as np

from ._jit import njit

from .deposit import Deposit, exchange_all, surface_composition
from .errors import ParameterError, SimulationError, quote
from .mixture import Mixture, _check_finite, _check_positive
from .silo import SurfaceOnDeposit, _check_count, _check_stepping, start_surface
from .surface import cylindrical as ck
from .surface.kernel import (downhill_angle, exchange_rates, face_directions, land_on,
                             stable_dt)

__all__ = ["CylindricalSilo", "CylindricalDeposit", "fill_duration_cylindrical", "metrics",
           "radial_segregation", "layers_at", "layer_measurement", "LAYER_LINES", "mean_height", "build", "plan", "METRIC_UNITS"]

_THETA_MAX = 0.5 * math.pi
OK, PAUSED, FULL, BROKEN = 0, 1, 2, 3


@njit(cache=True)
def _begin_step(h, R1, R2, layer1, layer2, layert, vol1, vol2, tsum, cap, colvol, top,
               table, lam, dr, v, gamma, cfl, gamma_dt, dt_max, small_angle, layer_volume,
               t, t_end, theta, phi1, G1, G2, q1, q2, fast, cfl_uphill, Q1, Q2, face_area,
               area, work):
    """Everything of a step but the update (as :func:`fipy_granular.silo._begin_step`).

    The upwinded downhill angle (Rouy-Tourin, eq. dot_h), the surface
    composition, the exchange rates (eq. canonical with percolation), the
    stable step landing on ``t_end`` and the settling with the deposit.  The
    deposit's books are per unit area, so the proposed exchange of ring i is
    ``Gamma_a dt`` (a thickness).  On return ``G1, G2`` hold the rates
    actually carried out.  With ``fast`` the exchange is integrated exactly
    over the step (:func:`fipy_granular.surface.cylindrical.exact_exchange`)
    and the step is that of :func:`fipy_granular.surface.cylindrical.fast_dt`
    (``cfl`` the outflow limit, ``cfl_uphill`` the uphill one); without, the
    explicit rates and :func:`~fipy_granular.surface.kernel.stable_dt`, bit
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
        dt = land_on(t, min(ck.fast_dt(h, R1, R2, dr, v, gamma, cfl, cfl_uphill, face_area,
                                       area, small_angle), dt_max), t_end)
        ck.exact_exchange(h, theta, phi1, R1, R2, table, _THETA_MAX, lam, dt, v, Q1, Q2,
                          face_area, area, work, q1, q2)
    else:
        fastest = exchange_rates(theta, phi1, R1, R2, table, _THETA_MAX, lam, G1, G2)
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
            return t, steps, 2, bad
        ck.update_surface(h, R1, R2, G1, G2, dt, v, Q1, Q2, face_area, area, work)
        t, bad = ck.end_step(h, R1, R2, t, dt, t_end)
        steps += 1
        if bad >= 0:
            return t, steps, 3, bad
    return t, steps, (0 if t >= t_end else 1), -1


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
        :class:`~fipy_granular.deposit.Deposit` keeps them with ``dx = 1``.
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

    @property
    def z(self):
        return self.y

    def fields(self):
        """``phi1, phi2, fill, t_laid, volume1, volume2, floor``, (nz, nr) arrays, true volumes."""
        out = super().fields()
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
    Q_2``.  Approximate (the real heap is not straight); for an empty flat silo.
    """
    rw = _check_positive("radius", radius)
    rise = _check_finite("rise", rise)
    rs = 2.0 * mixture.grain_size if spout_radius is None else \
        _check_positive("spout_radius", spout_radius)
    Q = sum(float(q) for q in feed)
    if not Q > 0:
        raise ParameterError(f"feed = {quote(feed)}: Q1 + Q2 must be > 0")
    t11, t22, _, _ = mixture.angles
    cone = 2 * math.pi * math.tan(0.5 * (t11 + t22)) * (rw**3 / 6 - rw * rs**2 / 2 + rs**3 / 3)
    return (cone + rise * math.pi * (rw - rs) * (rw + rs)) / Q


class CylindricalSilo(SurfaceOnDeposit):
    """A cylindrical silo filled with a mixture from a spout on its axis.

    Parameters
    ----------
    mixture : Mixture
    radius : float
        Wall radius ``r_w``.
    nr : int
        Rings of ``[r_s, r_w]`` (surface mesh and deposit columns).
    height : float
        Height H of the (r, z) section kept as the deposit.
    nz : int
        Rows of the deposit section.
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
        Step control of ``stepping="reference"`` as :class:`~fipy_granular.silo.Silo`
        (``cfl <= 0.5``).
    stepping : {"fast", "reference"}
        ``"fast"`` (default, as the 2-D silo): the exchange integrated exactly
        over a step, the step limited by each ring's outflow (``fast_cfl``) and
        the uphill motion of the surface (``fast_uphill``), both in (0, 1]
        (:func:`fipy_granular.surface.cylindrical.fast_dt`).  ``"reference"``: the
        explicit scheme.  Both have the same steady states.
    """

    def __init__(self, mixture, radius, nr, height, nz, feed=None, spout_radius=None,
                 initial="empty", heap_angle=None, surface_layer=None, small_angle=False,
                 floor=None, backend="numba", cfl=0.2, gamma_dt=0.1, dt_max=None,
                 stepping="fast", fast_cfl=1.0, fast_uphill=0.8):
        if not isinstance(mixture, Mixture):
            raise ParameterError(f"mixture = {quote(mixture)}: must be a fipy_granular.Mixture")
        self.mixture = mixture
        d = mixture.grain_size
        self.radius = _check_positive("radius", radius)
        self.spout_radius = (2.0 * d if spout_radius is None
                             else _check_positive("spout_radius", spout_radius))
        if self.spout_radius >= self.radius:
            raise ParameterError(f"spout_radius = {quote(spout_radius)}: must be smaller than "
                                 f"radius = {self.radius:g}")
        self.height = _check_positive("height", height)
        self.nr = _check_count("nr", nr, 3)
        self.nz = _check_count("nz", nz, 1)
        if feed is None:
            q = math.pi * self.spout_radius * mixture.v * d
            feed = (q, q)
        try:
            Q1, Q2 = (float(q) for q in feed)
        except (TypeError, ValueError):
            raise ParameterError(f"feed = {quote(feed)}: must be a pair (Q1, Q2)") from None
        for name, val in (("feed Q1", Q1), ("feed Q2", Q2)):
            if not math.isfinite(val) or val < 0:
                raise ParameterError(f"{name} = {val!r}: must be finite and >= 0")
        if Q1 + Q2 <= 0:
            raise ParameterError(f"feed = {quote(feed)}: Q1 + Q2 must be > 0")
        self.feed = (Q1, Q2)
        self.small_angle = bool(small_angle)
        self.cfl = _check_positive("cfl", cfl)
        if self.cfl > 0.5:
            raise ParameterError(f"cfl = {cfl!r}: must be <= 0.5 (a peak ring feeds both faces)")
        self.gamma_dt = _check_positive("gamma_dt", gamma_dt)
        if self.gamma_dt > 0.5:
            raise ParameterError(f"gamma_dt = {gamma_dt!r}: must be <= 0.5")
        self.dt_max = math.inf if dt_max is None else _check_positive("dt_max", dt_max)
        self.stepping, self.fast_cfl, self.fast_uphill = _check_stepping(
            stepping, fast_cfl, fast_uphill)
        self._fast = stepping == "fast"
        self._cfl = self.fast_cfl if self._fast else self.cfl
        if backend not in ("numba", "fipy"):
            raise ParameterError(f"backend = {quote(backend)}: must be 'numba' or 'fipy'")
        self.backend = backend
        self.dr = (self.radius - self.spout_radius) / self.nr
        self.faces, self.face_area, self.area = ck.ring_geometry(self.spout_radius, self.dr,
                                                                 self.nr)
        self.r = 0.5 * (self.faces[1:] + self.faces[:-1])
        self.surface_layer = (d if surface_layer is None
                              else _check_positive("surface_layer", surface_layer))
        b, h0, self.heap_angle = start_surface(mixture, self.r, self.radius - self.r, floor,
                                               initial, heap_angle)
        self.deposit = CylindricalDeposit(self.spout_radius, self.radius, self.nr, self.height,
                                          self.nz, floor=b, surface_layer=self.surface_layer)
        phi_feed = Q1 / (Q1 + Q2)
        if np.max(h0) >= self.height:
            raise ParameterError(f"height = {self.height!r}: below the initial surface "
                                 f"({np.max(h0):.4g})")
        self.deposit.lay_initial(h0 - b, phi_feed)
        self._start()

    # ------------------------------------------------------------------ state
    @property
    def _spacing(self):
        return self.dr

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
        ck.radial_fluxes(self.h, self.R1, self.R2, self.face_area, self.mixture.v, F1, F2)
        return -F1, -F2

    def state_spec(self):
        """What a checkpoint must hold: ``name -> (shape, kind, low, high)`` (see Silo)."""
        n, nz = self.nr, self.nz
        # R may hold round-off below zero (the step accepts R >= -1e-12): so may its checkpoint
        spec = dict(h=((n,), "f", None, None), R1=((n,), "f", -1e-12, None),
                    R2=((n,), "f", -1e-12, None), t=((), "f", 0.0, None),
                    steps=((), "i", 0, None))
        for k in ("vol1", "vol2", "tsum"):
            spec[k] = ((nz, n), "f", 0.0, None)
        for k in ("colvol", "layer1", "layer2", "layert"):
            spec[k] = ((n,), "f", 0.0, None)
        spec["top"] = ((n,), "i", 0, nz)
        return spec

    @property
    def cells(self):
        """Cells a step updates (the rings of the surface mesh)."""
        return self.nr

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
        t, steps, status, where = _advance(
            self.h, self.R1, self.R2, *d.arrays(), self._table, mix.lam, self.dr, mix.v,
            mix.gamma, self.feed[0], self.feed[1], self.face_area, self.area, self._cfl,
            self.gamma_dt, self.dt_max, self.small_angle, d.layer_volume, self.t, t_end,
            max_steps, self._fast, self.fast_uphill)
        self.t = t
        self.steps += steps
        self._raise_on(status, where)
        return steps

    def _raise_on(self, status, where):
        if status == FULL:
            raise SimulationError(f"the deposit reached the top of the silo (height = "
                                  f"{self.height:g}) in ring {where} at t = {self.t:.6g}: "
                                  "give a larger height")
        if status == BROKEN:
            knobs = (f"fast_cfl (now {self.fast_cfl:g}) or fast_uphill (now "
                     f"{self.fast_uphill:g})" if self._fast else
                     f"cfl (now {self.cfl:g}) or gamma_dt (now {self.gamma_dt:g})")
            raise SimulationError(f"the state turned non-finite or negative in ring {where} at "
                                  f"t = {self.t:.6g} (step {self.steps}): lower {knobs}")

    def _advance_fipy(self, t_end, max_steps):
        from .surface.fipy_cylindrical import FipyCylindricalSurface
        if self._fipy is None:
            self._fipy = FipyCylindricalSurface(self.nr, self.dr, self.spout_radius,
                                                self.mixture.v, self.feed[0], self.feed[1],
                                                self.area[0], self.h, self.R1, self.R2)
        fs, d, mix, n = self._fipy, self.deposit, self.mixture, self.nr
        theta, phi1, G1, G2, q1, q2 = (np.empty(n) for _ in range(6))
        dirs = np.empty(n + 1)
        work = np.empty(2 * (n + 1))
        steps = 0
        while self.t < t_end and steps < max_steps:
            dt, bad = _begin_step(self.h, self.R1, self.R2, *d.arrays(), self._table, mix.lam,
                                  self.dr, mix.v, mix.gamma, self._cfl, self.gamma_dt,
                                  self.dt_max, self.small_angle, d.layer_volume, self.t,
                                  t_end, theta, phi1, G1, G2, q1, q2, self._fast,
                                  self.fast_uphill, self.feed[0], self.feed[1],
                                  self.face_area, self.area, work)
            if bad >= 0:
                self._raise_on(FULL, bad)
            face_directions(self.h, dirs)
            fs.step(dirs, G1, G2, dt)
            self.h[...], self.R1[...], self.R2[...] = fs.values()
            self.t, bad = ck.end_step(self.h, self.R1, self.R2, self.t, dt, t_end)
            self.steps += 1
            steps += 1
            if bad >= 0:
                self._raise_on(BROKEN, bad)
        return steps

    def run(self, until, output=None, every=None, progress=None, on_frame=None,
            overwrite=False):
        """Fill until time ``until``, writing a ParaView series every ``every`` of time.

        As :meth:`fipy_granular.silo.Silo.run`: frames at whole multiples of
        ``every`` (and at ``until``) driven by a
        :class:`~fipy_granular.controller.Controller`; ``output`` gets
        ``deposit.pvd`` (the (r, z) section) and ``surface.pvd``
        (:func:`fipy_granular.io.vtk_cylinder.datasets`); ``overwrite`` as
        there.  Returns ``self``.
        """
        from .controller import run_to
        from .io.vtk import series_for
        writer = None if output is None else series_for(self._writers, output, overwrite)
        write = None if writer is None else (lambda m: writer.write_datasets(m.t, _datasets(m)))
        return run_to(self, until, every, write, progress, on_frame)


def _datasets(silo):
    from .io.vtk_cylinder import datasets
    return datasets(silo)


# ------------------------------------------------------------------ metrics
_D3 = "d^3 (grain volumes)"
METRIC_UNITS = {
    "t": "1/gamma: simulated time",
    "steps": "1 (count): steps taken",
    "wall_time_s": "s: compute time of the run (wall clock)",
    "grain_size": "model length unit of d = v/gamma",
    "rise_rate.measured": "d gamma (grain sizes per 1/gamma): d(mean h)/dt over the last "
                          "quarter of the run (area-weighted mean)",
    "rise_rate.expected": "d gamma: (Q1 + Q2) / (pi (r_w^2 - r_s^2))",
    "radial_segregation.z": "d (grain sizes): height of the row read, half the lowest "
                            "static surface",
    "radial_segregation.phi1_axis": "1 (volume fraction): volume-weighted phi_1 of the "
                                    "innermost tenth of [r_s, r_w] at that height",
    "radial_segregation.phi1_wall": "1 (volume fraction): volume-weighted phi_1 of the "
                                    "outermost tenth of [r_s, r_w] at that height",
    "radial_segregation.front_radius": "d (grain sizes): r where phi_1 crosses half-way "
                                       "between its axis and wall values (null: none)",
    "radial_segregation.phi1_mean": "1 (volume fraction): phi_1 of the whole row",
    "radial_segregation.surface_phi1_axis": "1 (volume fraction): mean phi_1 of the static "
                                            "surface layer (being laid now) over the "
                                            "innermost tenth",
    "radial_segregation.surface_phi1_wall": "1 (volume fraction): the same over the "
                                            "outermost tenth",
}
#: the vertical lines of the layer measurement of a run (fractions of r_w)
LAYER_LINES = (0.7, 0.85)
for _f in LAYER_LINES:
    _k = f"layers_{round(100 * _f)}"
    METRIC_UNITS.update({
        f"{_k}.r": f"d (grain sizes): the vertical line r = {_f:g} r_w",
        f"{_k}.count": "1 (count): layer pairs there within the window (the 2-D silo's "
                       "layer measurement: swing >= min_swing, upper three quarters of the fill)",
        f"{_k}.wavelength": "d (grain sizes): mean height of a layer pair (null: fewer "
                            "than two)",
        f"{_k}.swing": "1 (volume fraction): mean change of phi_1 between extremes",
        f"{_k}.z_from": "d (grain sizes): bottom of the window",
        f"{_k}.z_to": "d (grain sizes): top of the window, the static surface",
        f"{_k}.min_swing": "1 (volume fraction): smallest change between extremes counted",
    })
del _f, _k
#: the dimensional metrics and their kinds (for their physical values, units.physical_metrics)
METRIC_KINDS = {"t": "time", "grain_size": "length", "rise_rate.measured": "speed",
                "rise_rate.expected": "speed", "radial_segregation.z": "length",
                "radial_segregation.front_radius": "length"}
for _f in LAYER_LINES:
    for _k in ("r", "wavelength", "z_from", "z_to"):
        METRIC_KINDS[f"layers_{round(100 * _f)}.{_k}"] = "length"
for _sp in ("species1", "species2"):
    for _k in ("poured", "rolling", "deposited"):
        METRIC_KINDS[f"mass_balance.{_sp}.{_k}"] = "volume"
del _f, _k
for _sp in ("species1", "species2"):
    METRIC_UNITS.update({
        f"mass_balance.{_sp}.poured": f"{_D3}: volume poured through the spout, Q_a t",
        f"mass_balance.{_sp}.rolling": f"{_D3}: volume rolling, sum of 2 pi r R_a dr",
        f"mass_balance.{_sp}.deposited": f"{_D3}: volume laid since the start",
        f"mass_balance.{_sp}.relative_residual":
            "1 (fraction of poured): (poured - rolling - deposited) / poured",
    })
del _sp


def radial_segregation(model, z=None):
    """Laid phi_1 along r at height ``z`` (default half the lowest surface); a dict of numbers.

    ``phi1_axis``, ``phi1_wall``: volume-weighted phi_1 of the occupied cells
    of the row in the innermost and outermost tenth of ``[r_s, r_w]``;
    ``front_radius``: where the row's phi_1 first crosses half-way between them
    (NaN unless they differ by 0.1); ``phi1_mean``: the whole row;
    ``surface_phi1_axis``, ``surface_phi1_wall``: the static surface layer
    (what is laid now, the steady profile once reached).  Below the cone the
    heap built before reaching the wall (``z < tan(theta) (r_w - r)``) the row
    holds what was laid then, not the steady filling.
    """
    dep = model.deposit
    f = dep.fields()
    if z is None:
        z = 0.5 * float(np.min(model.h))
    j = min(max(int(z / dep.dz), 0), dep.nz - 1)
    v1, v2 = f["volume1"][j], f["volume2"][j]
    full = np.nan_to_num(f["fill"][j]) > 0.5
    span = model.radius - model.spout_radius
    inner = full & (model.r < model.spout_radius + 0.1 * span)
    outer = full & (model.r > model.radius - 0.1 * span)

    def mean(sel):
        tot = (v1 + v2)[sel].sum()
        return float(v1[sel].sum() / tot) if tot > 0 else math.nan
    pa, pw = mean(inner), mean(outer)
    front = math.nan
    phi = f["phi1"][j]
    if math.isfinite(pa) and math.isfinite(pw) and abs(pa - pw) > 0.1:
        mid = 0.5 * (pa + pw)
        s = np.where(full, np.sign(phi - mid), 0.0)
        cross = np.nonzero(s[:-1] * s[1:] < 0)[0]
        if cross.size:
            k = cross[0]
            front = float(model.r[k] + (mid - phi[k]) / (phi[k + 1] - phi[k]) * model.dr)
    surf = model.phi1

    def ring_mean(rings):  # NaN where the tenth holds no ring (a very coarse grid)
        values = surf[rings]
        return float(values.mean()) if values.size else math.nan
    return dict(z=j * dep.dz + 0.5 * dep.dz, phi1_axis=pa, phi1_wall=pw, front_radius=front,
                phi1_mean=mean(full), surface_phi1_axis=ring_mean(inner_rings(model)),
                surface_phi1_wall=ring_mean(outer_rings(model)))


def inner_rings(model):
    """Rings of the innermost tenth of [r_s, r_w]."""
    return model.r < model.spout_radius + 0.1 * (model.radius - model.spout_radius)


def outer_rings(model):
    """Rings of the outermost tenth of [r_s, r_w]."""
    return model.r > model.radius - 0.1 * (model.radius - model.spout_radius)


def metrics(model, frame_means=(), config_hash=None):
    """Numbers that describe a finished cylindrical run, each with its unit (like run_metrics).

    Parameters
    ----------
    model : CylindricalSilo
    frame_means : sequence of (t, mean h)
        Area-weighted mean surface height at the output frames; the measured
        rise rate is the slope through those of the last quarter of the run.
    config_hash : str, optional

    Returns
    -------
    dict
        ``t, steps, wall_time_s, grain_size, config_hash, mass_balance``
        (volumes in d^3), ``rise_rate`` (``measured, expected, note``),
        ``radial_segregation`` (:func:`radial_segregation` in grain sizes),
        ``units`` (:data:`METRIC_UNITS`).  Non-finite values are None.
    """
    from .analysis import _clean
    d, g = model.mixture.grain_size, model.mixture.gamma
    measured = math.nan
    tail = [(t, h) for t, h in frame_means if t >= 0.75 * model.t]
    if len(tail) >= 2:
        ts, hs = np.array(tail, dtype=float).T
        if np.ptp(ts) > 0:
            measured = float(np.polyfit(ts, hs, 1)[0])
    balance = model.mass_balance()
    for sp in balance.values():
        for k in ("poured", "rolling", "deposited"):
            sp[k] = sp[k] / d**3
    seg = radial_segregation(model)
    seg["z"] /= d
    seg["front_radius"] /= d
    lines = {}
    for frac in LAYER_LINES:
        lay = layer_measurement(model, frac * model.radius)
        lines[f"layers_{round(100 * frac)}"] = dict(
            r=lay["r"] / d, count=lay["count"], wavelength=lay["wavelength"] / d,
            swing=lay["swing"], z_from=lay["z_range"][0] / d, z_to=lay["z_range"][1] / d,
            min_swing=lay["min_swing"])
    return _clean(dict(
        t=model.t * g, steps=model.steps, wall_time_s=model.wall_time, grain_size=d,
        config_hash=config_hash, mass_balance=balance,
        rise_rate=dict(measured=measured / (d * g), expected=model.rise_rate / (d * g),
                       note="d(mean h)/dt over the last quarter of the run, grain sizes "
                            "per 1/gamma"),
        radial_segregation=seg, **lines, units=dict(METRIC_UNITS)))


def mean_height(model):
    """Area-weighted mean static surface height (for ``frame_means``)."""
    return float((model.h * model.area).sum() / model.area.sum())


class _SectionView:
    """The (r, z) section seen as a 2-D deposit with x = r - r_s (for :mod:`.analysis`)."""

    def __init__(self, model):
        dep = model.deposit
        self._dep = dep
        self.length = model.radius - model.spout_radius
        self.height = dep.height
        self.nx, self.ny = dep.nr, dep.nz
        self.dx, self.dy = dep.dr, dep.dz
        self.x = model.r - model.spout_radius
        self.y = dep.y

    def fields(self):
        return self._dep.fields()

    def surface_height(self):
        return self._dep.surface_height()


def layer_measurement(model, r, min_swing=None, window=None):
    """The 2-D silo's layer measurement on the vertical line at radius ``r``.

    As :func:`fipy_granular.analysis.layer_measurement`: heights from
    ``floor + window (top - floor)`` to the static surface ``top`` of the
    ring holding ``r``, extremes of phi_1 that stand out by ``min_swing``
    (defaults: the 2-D silo's, 0.5 and a quarter of the fill left out).
    Returns :func:`layers_at`'s dict with ``r``, ``z_range``, ``min_swing``
    and ``window``.
    """
    from .analysis import LAYER_MIN_SWING, LAYER_WINDOW
    min_swing = LAYER_MIN_SWING if min_swing is None else min_swing
    window = LAYER_WINDOW if window is None else window
    r = _check_finite("r", r)
    if not model.spout_radius <= r <= model.radius:
        raise ParameterError(f"r = {quote(r)}: must lie in [{model.spout_radius:g}, "
                             f"{model.radius:g}]")
    dep = model.deposit
    i = min(int((r - model.spout_radius) / model.dr), model.nr - 1)
    top = float(dep.surface_height()[i])
    floor = float(dep.floor[i])
    z_range = (floor + window * (top - floor), top)
    out = layers_at(model, r, min_swing=min_swing, z_range=z_range)
    out.update(r=float(r), z_range=z_range, min_swing=float(min_swing), window=float(window))
    return out


def layers_at(model, r, min_swing=0.1, z_range=None):
    """Layer pairs going up the vertical line at radius ``r``
    (:func:`fipy_granular.analysis.layers` on the (r, z) section)."""
    from .analysis import layers
    r = _check_finite("r", r)
    if not model.spout_radius <= r <= model.radius:
        raise ParameterError(f"r = {quote(r)}: must lie in [{model.spout_radius:g}, "
                             f"{model.radius:g}]")
    return layers(_SectionView(model), r - model.spout_radius, min_swing=min_swing,
                  y_range=z_range)


# ------------------------------------------------------------------ configs
#: the [cylinder] and [feed] keys this model wants (section -> key -> (type, default, meaning));
#: config.py owns the schema, this is the proposal it is built from
#: the config keys: see :data:`fipy_granular.config.CYLINDER_SCHEMA`


def plan(cfg, base_dir=None):
    """Derived numbers of a configured cylindrical run, in grain sizes and 1/gamma.

    ``cfg`` is resolved (every key of :data:`fipy_granular.config.CYLINDER_SCHEMA` and ``[run]`` set, a
    ``mixture`` section with the four angles in degrees).  Returns ``floor``
    (at the ring centres), ``initial``, ``feed`` ``(Q1, Q2)``, ``poured``
    (volume), ``duration``, ``need`` (height the fill needs) and ``rings``.
    """
    from .config import geometry_floor
    m, c, f, r = cfg["mixture"], cfg["cylinder"], cfg["feed"], cfg["run"]
    rw, rs, nr = c["radius"], c["spout_radius"], c["nr"]
    dr = (rw - rs) / nr
    faces, _, area = ck.ring_geometry(rs, dr, nr)
    rc = 0.5 * (faces[1:] + faces[:-1])
    span = rw - rs
    floor = geometry_floor(c["geometry"], (rw - rc) / span, base_dir) * span
    mean_angle = 0.5 * (m["theta11"] + m["theta22"])
    steep = math.tan(math.radians(max(m["theta11"], m["theta22"], m["theta12"], m["theta21"])))
    cone = np.maximum(floor, floor[-1] + math.tan(math.radians(mean_angle)) * (rw - rc))
    if c["initial"] == "heap":
        ang = mean_angle if c["heap_angle"] is None else c["heap_angle"]
        initial = np.maximum(floor, floor[-1] + math.tan(math.radians(ang)) * (rw - rc))
    else:
        initial = floor
    q_default = math.pi * rs
    Q1 = q_default if f.get("Q1") is None else f["Q1"]
    Q2 = q_default if f.get("Q2") is None else f["Q2"]
    Q = Q1 + Q2
    annulus = math.pi * span * (rw + rs)
    if r.get("duration") is not None:
        duration = r["duration"]
        poured = duration * Q
    else:
        poured = float((np.maximum(cone - initial, 0.0) * area).sum()) + r["rise"] * annulus
        duration = poured / Q
    need = float(np.max(np.maximum(initial, floor[-1] + steep * (rw - rc)))) + poured / annulus + 5
    return dict(floor=floor, initial=initial, feed=(Q1, Q2), poured=poured, duration=duration,
                need=need, rings=nr)


def build(cfg, base_dir=None):
    """A :class:`CylindricalSilo` from a resolved config, and the run plan (model units).

    As :func:`fipy_granular.config.build`: returns ``(model, dict(until, every,
    grain_size, gamma))``.  Lengths of the config are in grain sizes, the
    feed in ``v d^2``, times in ``1/gamma``; ``height`` and ``nz`` default to
    what the fill needs (2 rows per grain size).
    """
    from .config import mixture_from_config
    mix = mixture_from_config(cfg["mixture"])
    d = mix.grain_size
    c, r = cfg["cylinder"], cfg["run"]
    p = plan(cfg, base_dir)
    height, nz = _section_size(cfg, p)
    model = CylindricalSilo(
        mix, c["radius"] * d, c["nr"], height * d, nz,
        feed=tuple(q * mix.v * d * d for q in p["feed"]), spout_radius=c["spout_radius"] * d,
        initial="heap" if c["initial"] == "heap" else "empty", heap_angle=c["heap_angle"],
        surface_layer=c["surface_layer"] * d, small_angle=c["small_angle"],
        floor=p["floor"] * d, backend=r["backend"], cfl=r["cfl"], gamma_dt=r["gamma_dt"],
        stepping=r["stepping"], fast_cfl=r["fast_cfl"], fast_uphill=r["fast_uphill"])
    until = p["duration"] / mix.gamma
    return model, dict(until=until, every=until / r["frames"], grain_size=d, gamma=mix.gamma)


def _section_size(cfg, p=None):
    """Height (grain sizes) and rows of the deposit section of a config: given, or enough."""
    c = cfg["cylinder"]
    if c["height"] is not None:
        height = c["height"]
    else:
        height = float(math.ceil((plan(cfg) if p is None else p)["need"]))
    nz = c["nz"] if c["nz"] is not None else int(math.ceil(2 * height))
    return height, nz
