"""Time-dependent filling of a 2-D silo: the loop that owns time.

Each step (explicit, MODEL.md numerical facts):

1. the surface flow turns (h, R_1, R_2) and the surface composition phi into
   exchange rates ``Gamma_a`` (:mod:`fipy_granular.surface.kernel`);
2. the deposit settles what can be laid or picked up in each column
   (:mod:`fipy_granular.deposit`);
3. the surface flow advances R_1, R_2 (convection downhill, exchange, influx
   at the pour point) and h by the settled exchange.

The step obeys the convection CFL number, the exchange rates (``rate dt <=
gamma_dt``, rate at least gamma) and the uphill motion of the surface (:func:`~fipy_granular.surface.kernel.stable_dt`), and lands
exactly on the times at which output is due.  ``backend="numba"`` runs the
loop compiled; ``backend="fipy"`` advances the conservation laws with FiPy
terms (:class:`~fipy_granular.surface.fipy_flow.FipySurface`) - the same
discretisation, one solve per variable and step, for reference and tests.
"""

import math
import time

import numpy as np
from numba import njit

from .deposit import Deposit, exchange_all, surface_composition
from .mixture import Mixture, ParameterError, _check_finite, _check_positive, check_fraction
from .surface.kernel import (downhill_angle, exchange_rates, face_directions, land_on,
                             stable_dt, update_surface)

__all__ = ["Silo", "SimulationError"]

OK, PAUSED, FULL, BROKEN = 0, 1, 2, 3
_THETA_MAX = 0.5 * math.pi


from .errors import SimulationError  # noqa: E402 (re-exported)


@njit(cache=True)
def _advance(h, R1, R2, layer1, layer2, layert, vol1, vol2, tsum, cap, colvol, top,
             table, lam, dx, v, gamma, J1, J2, cfl, gamma_dt, dt_max, small_angle,
             layer_volume, t, t_end, max_steps):
    """Compiled loop: step from t until t_end or max_steps; returns (t, steps, status, where)."""
    n = h.shape[0]
    theta = np.empty(n)
    phi1 = np.empty(n)
    G1 = np.empty(n)
    G2 = np.empty(n)
    q1 = np.empty(n)
    q2 = np.empty(n)
    a1 = np.empty(n)
    a2 = np.empty(n)
    work = np.empty(2 * (n + 1))
    steps = 0
    while t < t_end and steps < max_steps:
        downhill_angle(h, dx, small_angle, theta)
        surface_composition(layer1, layer2, R1, R2, phi1)
        fastest = exchange_rates(theta, phi1, R1, R2, table, 0.5 * math.pi, lam, G1, G2)
        dt = land_on(t, min(stable_dt(R1, R2, dx, v, gamma, cfl, gamma_dt, fastest), dt_max),
                     t_end)
        for i in range(n):
            q1[i] = G1[i] * dt * dx
            q2[i] = G2[i] * dt * dx
        bad = exchange_all(q1, q2, t + dt, layer_volume, layer1, layer2, layert,
                           vol1, vol2, tsum, cap, colvol, top, a1, a2)
        if bad >= 0:
            return t, steps, FULL, bad
        for i in range(n):
            G1[i] = a1[i] / (dt * dx)
            G2[i] = a2[i] / (dt * dx)
        update_surface(h, R1, R2, G1, G2, dt, dx, v, J1, J2, work)
        t = t_end if t + dt >= t_end else t + dt
        steps += 1
        for i in range(n):
            if not (math.isfinite(h[i]) and R1[i] >= -1e-12 and R2[i] >= -1e-12
                    and math.isfinite(R1[i]) and math.isfinite(R2[i])):
                return t, steps, BROKEN, i
    return t, steps, (OK if t >= t_end else PAUSED), -1


class Silo:
    """A 2-D silo (granular Hele-Shaw cell) being filled with a mixture.

    Parameters
    ----------
    mixture : Mixture
    length : float
        Width L; grains are poured at x = L and roll towards the wall x = 0.
    nx : int
        Cells along the slope (surface mesh and deposit columns).
    height : float
        Height H of the cross-section kept as the deposit.
    ny : int
        Cell rows of the deposit mesh.
    feed : (float, float)
        Influx ``(J_1, J_2)`` at the pour point, volume per unit time and
        cell width (``v R_a = J_a`` there).
    initial : {"empty", "heap"} or array_like
        Empty silo (flat or given floor), a heap at ``heap_angle`` rising
        from the wall's foot to the pour point, or a user profile h_0(x) at
        the cell centres.  An initial heap has the feed composition.
    heap_angle : float, optional
        Degrees; default the mean of the two pure repose angles.
    surface_layer : float, optional
        Thickness of the static surface layer whose composition the exchange
        sees; default one grain size ``v / gamma``.
    small_angle : bool
        Use the paper's ``theta = dh/dx`` instead of ``arctan(dh/dx)``.
    floor : array_like or callable, optional
        Floor height at the cell centres (or a function of x); default flat.
    backend : {"numba", "fipy"}
    cfl, gamma_dt, dt_max : float
        Step control: ``v dt/dx <= cfl``, ``max(gamma, |M_aa|) dt <= gamma_dt``,
        ``gamma R dt/dx <= cfl``, ``dt <= dt_max``.
    """

    def __init__(self, mixture, length, nx, height, ny, feed=(0.5, 0.5), initial="empty",
                 heap_angle=None, surface_layer=None, small_angle=False, floor=None,
                 backend="numba", cfl=0.2, gamma_dt=0.1, dt_max=None):
        if not isinstance(mixture, Mixture):
            raise ParameterError(f"mixture = {mixture!r}: must be a fipy_granular.Mixture")
        self.mixture = mixture
        self.length = _check_positive("length", length)
        self.height = _check_positive("height", height)
        self.nx = _check_count("nx", nx, 3)
        self.ny = _check_count("ny", ny, 1)
        try:
            J1, J2 = (float(j) for j in feed)
        except (TypeError, ValueError):
            raise ParameterError(f"feed = {feed!r}: must be a pair (J1, J2)") from None
        for name, val in (("feed J1", J1), ("feed J2", J2)):
            if not math.isfinite(val) or val < 0:
                raise ParameterError(f"{name} = {val!r}: must be finite and >= 0")
        if J1 + J2 <= 0:
            raise ParameterError(f"feed = {feed!r}: J1 + J2 must be > 0")
        self.feed = (J1, J2)
        self.small_angle = bool(small_angle)
        self.cfl = _check_positive("cfl", cfl)
        if self.cfl > 0.5:
            raise ParameterError(f"cfl = {cfl!r}: must be <= 0.5 (a peak cell feeds both faces)")
        self.gamma_dt = _check_positive("gamma_dt", gamma_dt)
        if self.gamma_dt > 0.5:
            raise ParameterError(f"gamma_dt = {gamma_dt!r}: must be <= 0.5")
        self.dt_max = math.inf if dt_max is None else _check_positive("dt_max", dt_max)
        if backend not in ("numba", "fipy"):
            raise ParameterError(f"backend = {backend!r}: must be 'numba' or 'fipy'")
        self.backend = backend
        self.dx = self.length / self.nx
        self.x = (np.arange(self.nx) + 0.5) * self.dx
        self.surface_layer = (mixture.grain_size if surface_layer is None
                              else _check_positive("surface_layer", surface_layer))

        if floor is None:
            b = np.zeros(self.nx)
        elif callable(floor):
            b = np.asarray(floor(self.x), dtype=float) * np.ones(self.nx)
        else:
            b = np.asarray(floor, dtype=float)
        if b.shape != (self.nx,) or not np.all(np.isfinite(b)):
            raise ParameterError(f"floor: must give {self.nx} finite heights")
        self.deposit = Deposit(self.length, self.nx, self.height, self.ny, floor=b,
                               surface_layer=self.surface_layer)

        phi_feed = J1 / (J1 + J2)
        if isinstance(initial, str):
            if initial == "empty":
                h0 = b.copy()
            elif initial == "heap":
                t11, t22, _, _ = mixture.angles
                ang = (math.degrees(0.5 * (t11 + t22)) if heap_angle is None
                       else _check_finite("heap_angle", heap_angle))
                if not 0 < ang < 90:
                    raise ParameterError(f"heap_angle = {heap_angle!r}: degrees in (0, 90)")
                self.heap_angle = ang
                h0 = np.maximum(b, b[0] + math.tan(math.radians(ang)) * self.x)
            else:
                raise ParameterError(f"initial = {initial!r}: must be 'empty', 'heap' or an array")
        else:
            h0 = np.asarray(initial, dtype=float)
            if h0.shape != (self.nx,) or not np.all(np.isfinite(h0)):
                raise ParameterError(f"initial: a profile needs {self.nx} finite heights")
            if np.any(h0 < b - 1e-12):
                raise ParameterError("initial: the profile lies below the floor")
        if np.max(h0) >= self.height:
            raise ParameterError(f"height = {self.height!r}: below the initial surface "
                                 f"({np.max(h0):.4g})")
        self.deposit.lay_initial(h0 - b, phi_feed)
        self.h = self.deposit.surface_height()
        self.R1 = np.zeros(self.nx)
        self.R2 = np.zeros(self.nx)
        self.t = 0.0
        self.steps = 0
        self.wall_time = 0.0
        self._initial_totals = self.deposit.totals()
        self._table = mixture.collision_table(theta_max=_THETA_MAX)
        self._fipy = None

    # ------------------------------------------------------------------ state
    @property
    def theta(self):
        """Upwinded downhill angle of each cell (radians), the one the exchange sees."""
        return downhill_angle(self.h, self.dx, self.small_angle, np.empty(self.nx))

    @property
    def phi1(self):
        """Composition phi_1 of the static surface layer."""
        return surface_composition(self.deposit.layer1, self.deposit.layer2, self.R1, self.R2,
                                   np.empty(self.nx))

    @property
    def rise_rate(self):
        """``w = (J_1 + J_2) / L``, the steady rise of the surface."""
        return sum(self.feed) / self.length

    def mass_balance(self):
        """Poured, rolling and deposited volume of each species, and the relative residual."""
        out = {}
        dep = self.deposit.totals()
        for a, (J, R) in enumerate(((self.feed[0], self.R1), (self.feed[1], self.R2))):
            poured = J * self.t
            rolling = float(R.sum() * self.dx)
            deposited = dep[a] - self._initial_totals[a]
            scale = max(poured, 1e-300)
            out[f"species{a + 1}"] = dict(poured=poured, rolling=rolling, deposited=deposited,
                                          relative_residual=(poured - rolling - deposited) / scale)
        return out

    def state(self):
        """All that a checkpoint needs (arrays copied)."""
        return dict(h=self.h.copy(), R1=self.R1.copy(), R2=self.R2.copy(),
                    t=self.t, steps=self.steps, **self.deposit.state())

    def restore(self, state):
        self.h[...] = state["h"]
        self.R1[...] = state["R1"]
        self.R2[...] = state["R2"]
        self.t = float(state["t"])
        self.steps = int(state["steps"])
        self.deposit.restore({k: state[k] for k in self.deposit.state()})
        self._fipy = None  # rebuilt from the restored state at the next step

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

    def _advance_numba(self, t_end, max_steps):
        d = self.deposit
        mix = self.mixture
        t, steps, status, where = _advance(
            self.h, self.R1, self.R2, *d.arrays(), self._table, mix.lam, self.dx, mix.v,
            mix.gamma, self.feed[0], self.feed[1], self.cfl, self.gamma_dt, self.dt_max,
            self.small_angle, d.layer_volume, self.t, t_end, max_steps)
        self.t = t
        self.steps += steps
        self._raise_on(status, where)
        return steps

    def _raise_on(self, status, where):
        if status == FULL:
            raise SimulationError(f"the deposit reached the top of the silo (height = "
                                  f"{self.height:g}) in column {where} at t = {self.t:.6g}: "
                                  "give a larger height")
        if status == BROKEN:
            raise SimulationError(f"the state turned non-finite or negative in cell {where} at "
                                  f"t = {self.t:.6g} (step {self.steps}): lower cfl (now "
                                  f"{self.cfl:g}) or gamma_dt (now {self.gamma_dt:g})")

    def _advance_fipy(self, t_end, max_steps):
        from .surface.fipy_flow import FipySurface
        if self._fipy is None:
            self._fipy = FipySurface(self.nx, self.dx, self.mixture.v, self.feed[0],
                                     self.feed[1], self.h, self.R1, self.R2)
        fs, d, mix, n = self._fipy, self.deposit, self.mixture, self.nx
        theta, phi1, G1, G2 = (np.empty(n) for _ in range(4))
        a1, a2, dirs = np.empty(n), np.empty(n), np.empty(n + 1)
        steps = 0
        while self.t < t_end and steps < max_steps:
            downhill_angle(self.h, self.dx, self.small_angle, theta)
            surface_composition(d.layer1, d.layer2, self.R1, self.R2, phi1)
            fastest = exchange_rates(theta, phi1, self.R1, self.R2, self._table, _THETA_MAX,
                                     mix.lam, G1, G2)
            dt = land_on(self.t, min(stable_dt(self.R1, self.R2, self.dx, mix.v, mix.gamma,
                                               self.cfl, self.gamma_dt, fastest),
                                     self.dt_max), t_end)
            bad = exchange_all(G1 * dt * self.dx, G2 * dt * self.dx, self.t + dt,
                               d.layer_volume, *d.arrays(), a1, a2)
            if bad >= 0:
                self._raise_on(FULL, bad)
            face_directions(self.h, dirs)
            fs.step(dirs, a1 / (dt * self.dx), a2 / (dt * self.dx), dt)
            self.h[...], self.R1[...], self.R2[...] = fs.values()
            self.t = t_end if self.t + dt >= t_end else self.t + dt
            self.steps += 1
            steps += 1
            if not (np.all(np.isfinite(self.h)) and self.R1.min() >= -1e-12
                    and self.R2.min() >= -1e-12):
                self._raise_on(BROKEN, int(np.argmin(np.minimum(self.R1, self.R2))))
        return steps

    def run(self, until, output=None, every=None, progress=None, on_frame=None,
            chunk_steps=5000):
        """Fill until time ``until``, writing a ParaView series every ``every`` of time.

        Frames fall at whole multiples of ``every`` (and at ``until``), so a
        run resumed from any saved state takes exactly the steps the
        uninterrupted run takes.

        Parameters
        ----------
        until : float
            End time.
        output : str or Path, optional
            Directory for the VTK series (``deposit.pvd``, ``surface.pvd``).
        every : float, optional
            Interval of simulated time between frames (default ``until / 20``).
        progress : callable, optional
            Called as ``progress(silo)`` after each chunk of at most
            ``chunk_steps`` steps; it may raise to stop the run between steps.
        on_frame : callable, optional
            Called as ``on_frame(silo)`` at each frame (after the writers).

        Returns
        -------
        Silo
            ``self``, for chaining.
        """
        until = _check_finite("until", until)
        if until < self.t:
            raise ParameterError(f"until = {until!r}: before the current time {self.t:g}")
        every = until / 20 if every is None else _check_positive("every", every)
        writer = None
        if output is not None:
            from .io.vtk import VTKSeries
            writer = VTKSeries(output)
            if not writer.frames or self.t == 0.0:
                writer.write(self)
        k = math.floor(self.t / every * (1 + 1e-12)) + 1
        while self.t < until:
            target = min(k * every, until)
            while self.t < target:
                self.advance(target, max_steps=chunk_steps)
                if progress is not None:
                    progress(self)
            if writer is not None:
                writer.write(self)
            if on_frame is not None:
                on_frame(self)
            k += 1
        return self


def _check_count(name, value, minimum):
    try:
        ivalue = int(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r}: must be an integer") from None
    if ivalue != value or ivalue < minimum:
        raise ParameterError(f"{name} = {value!r}: must be an integer >= {minimum}")
    return ivalue
