"""A thin rotating drum partly filled with a mixture: the canonical model on a turning bed.

The frame and the discretisation are in docs/model.md, section 5.3; in short:

- a disk of radius ``radius`` (grain sizes d = v/gamma) turns counter-clockwise at
  ``omega`` (units of gamma); the free surface is described about a fixed *reference
  chord* inclined at ``beta`` (default the mean of the pure repose angles; option
  ``angle``, degrees), at signed distance ``e`` from the axis, half-length ``c``;
  ``s`` in [-c, c] along it.  The bed rises through the chord for s > 0 at ``Omega s``:
  ``dh/dt = Omega s - Omega (e - h) dh/ds - (Gamma_1 + Gamma_2)``;
- **the bed below the chord** lives on a co-rotating polar grid (``n_rho x n_phi``
  cells); rotation is the exact relabelling of which cells are below the chord at
  ``Omega t``, so nothing is smeared; rings with ``rho < |e|`` (fill > 1/2) never meet
  the chord;
- **the static store** above the chord: one column per surface cell (``n`` cells of
  ``ds = 2 c / n``), its top ``surface_layer`` the static phase whose composition the
  exchange sees (as the silo's deposit, :mod:`fipy_granular.numerics.deposit`); the chord
  is a floor never eroded; the store's advection along the chord is off by default
  (``advect_store``: with it the store piles into the chord-wall corner);
- **the bed passes the chord**: cells leaving the bed on the rising side give their
  grains to the bottom of the store over ``s = sqrt(rho^2 - e^2)`` (every column receives
  exactly ``Omega s ds`` per unit time); cells entering on the falling side are filled
  from the store, then the layer, then the rolling grains (else a *void*, :meth:`Drum.voids`);
- **the rolling layer**: the silo's scheme (downhill convection at v, the exchange of
  eqs. canonical, M, xi with the Rouy-Tourin upwinded angle, settled with the store);
  grains reaching the lower end stop there;
- **start and slides**: the rolling layer starts steady, taken from the store; a column
  steeper than ``slide_angle`` over its lower neighbour sets half its excess rolling.

A flow law other than the paper's (docs/model.md, section 6.10.4) runs
:func:`~.kernels_flow.drum_advance_flow`, ``stepping="fast"`` (any law; section 5.3)
:func:`~.kernels_fast.drum_advance_fast`.  The step: ``stable_dt`` (fast: ``drum_fast_dt``)
with the drum's limits (``drum_limit``; :mod:`fipy_granular.numerics.stepping`), landing
exactly on ``t_end``.
"""

import math
import time

import numpy as np

from ...config.base import SURFACE_LAYER, check_memory
from ...errors import (ParameterError, SimulationError, check_count, check_finite, check_flag,
                       check_positive, quote)
from ...numerics.stepping import (BROKEN, DRUM_FAST_UPHILL, THETA_MAX, check_reference,
                                  check_stepping, drum_floor_speed)
from ...physics.flow import flow_law
from ...physics.mixture import Mixture, check_angle
from .bounds import (THICK_FLOW, THIN_FLOW, check_flow_depth, check_thick_flow,
                     check_thin_flow, chord_offset)
from .checkpoint import DrumCheckpoint
from .kernels import arc_inside, drum_advance
from .kernels_fast import drum_advance_fast
from .kernels_flow import drum_advance_flow
from .sizes import CELLS, FILL, INITIAL, OMEGA, RADIUS, ROTATIONS, bed_sizes, default_surface_cells

__all__ = ["Drum", "chord_offset", "check_thin_flow", "check_thick_flow", "check_flow_depth",
           "THIN_FLOW", "THICK_FLOW"]

_TWO_PI = 2.0 * math.pi


class Drum(DrumCheckpoint):
    """A thin rotating drum (a disk between two plates) partly filled with a mixture (the
    frame and the discretisation: the module docstring, docs/model.md, section 5.3).

    Parameters
    ----------
    mixture : Mixture
    radius : float
        Radius of the disk (the mixture's lengths), in (4, 1e4] grain sizes.
    fill : float
        Area fraction of the disk holding grains, in [0.05, 0.95].
    omega : float
        Angular speed, counter-clockwise, in (0, 1] gamma; the bed rises on
        the right (s > 0).
    n : int
        Surface cells along the chord, 8 to 1e6; default ``2 radius`` (cells of about
        one grain size, the model's only length).  The polar bed grid has,
        unless given, ``n_rho = n / 2`` rings and ``n_phi = 2 pi radius /
        (2 radius / n)`` sectors (cells about ``2 radius / n`` wide at the wall).
    surface_layer : float, optional
        Thickness of the static surface layer the exchange sees; default one
        grain size.
    initial : float or callable
        phi_1 of the bed at t = 0, or ``phi1(x, y)`` (arrays, lab
        coordinates, axis at the origin).
    angle : float, optional
        Inclination of the reference chord, degrees; default the mean of the
        pure repose angles.
    store : float, optional
        Initial thickness of the store above the chord (see the module
        docstring).
    n_rho, n_phi : int, optional
        The polar bed grid.
    cfl, gamma_dt : float
        Step control as in :class:`~fipy_granular.geometries.silo.model.Silo`.
    stepping : {"reference", "fast"}
        ``"reference"`` (the default) or ``"fast"``: the exchange integrated over a step,
        limited by ``fast_cfl`` and ``fast_uphill`` (in (0, 1]; ``fast_uphill`` 0.4 by
        default, half the silo's: docs/model.md, section 5.3, "Fast stepping").
    flow : FlowLaw, optional
        The flow law (:class:`fipy_granular.physics.flow.FlowLaw`), or its keywords
        ``law``, ``exchange_depth``, ``shear_rate``, ``stop_angle`` (docs/model.md,
        section 6.10.4, "The drum"); default the paper's thin law.  Finite-rate
        percolation and hysteresis (``percolation_speed``, ``start_angle``) through
        ``flow=``, as for the silo.
    """

    def __init__(self, mixture, radius, fill=0.5, omega=0.002, n=None, surface_layer=None,
                 initial=0.5, angle=None, store=None, slide_angle=None, advect_store=False,
                 n_rho=None, n_phi=None, cfl=0.2, gamma_dt=0.1, flow=None, law=None,
                 exchange_depth=None, shear_rate=None, stop_angle=None, stepping="reference",
                 fast_cfl=1.0, fast_uphill=DRUM_FAST_UPHILL):
        if not isinstance(mixture, Mixture):
            raise ParameterError(f"mixture = {quote(mixture)}: must be a fipy_granular.Mixture")
        self.mixture = mixture
        self.radius = RADIUS.check("radius", radius, mixture)  # the config's ranges (.sizes)
        self.fill = FILL.check("fill", fill)
        self.omega = check_positive("omega", omega)
        self.flow = flow_law(flow, law, exchange_depth, shear_rate,
                             stop_angle).for_mixture(mixture)
        check_flow_depth(self.omega, self.radius, mixture.v, self.flow)
        OMEGA.check("omega", omega, mixture)  # the config's (0, 1] gamma (the thick law's bound)
        self.n = (check_count("n", default_surface_cells(self.radius, mixture.grain_size), 8)
                  if n is None else CELLS.check("n", n))
        self.cfl, self.gamma_dt = check_reference(cfl, gamma_dt)
        self.stepping, self.fast_cfl, self.fast_uphill = check_stepping(stepping, fast_cfl,
                                                                        fast_uphill)
        d = mixture.grain_size
        self.surface_layer = (d if surface_layer is None
                              else SURFACE_LAYER.check("surface_layer", surface_layer, mixture))
        if angle is None:
            t11, t22, _, _ = mixture.angles
            self.beta = 0.5 * (t11 + t22)
        else:
            self.beta = math.radians(check_angle("angle", angle))
        top = max(math.degrees(a) for a in mixture.angles)
        slide = top + 10.0 if slide_angle is None else check_finite("slide_angle", slide_angle)
        if not math.degrees(self.beta) < slide < 89.0:
            given = (quote(slide_angle) if slide_angle is not None else
                     f"{slide:.4g} (the default: the largest repose angle + 10 degrees)")
            raise ParameterError(f"slide_angle = {given}: degrees between the chord's angle "
                                 f"({math.degrees(self.beta):.4g}) and 89")
        self.slide = math.radians(slide)
        self.advect_store = check_flag("advect_store", advect_store)
        R = self.radius
        area = self.fill * math.pi * R * R
        # the store's thickness depends on c, c on e: two fixed-point passes suffice
        c = R
        for _ in range(3):
            h0 = (2.0 * d + 2.0 * self.surface_layer + self._mean_layer(c)
                  if store is None else check_positive("store", store))
            e = chord_offset(R, max(area - 2.0 * c * h0, 1e-9 * area))
            c = math.sqrt(R * R - e * e)
        self.e, self.c, self.store0 = e, c, h0
        self.ds = 2.0 * c / self.n
        self.s = -c + (np.arange(self.n) + 0.5) * self.ds
        self.n_rho = check_count("n_rho", max(4, self.n // 2) if n_rho is None else n_rho, 2)
        drho = R / self.n_rho
        self.n_phi = check_count("n_phi", max(8, int(round(_TWO_PI * R / drho)))
                                  if n_phi is None else n_phi, 8)
        check_memory(bed_sizes(self.n, self.n_rho, self.n_phi,  # the config's check
                               len(self.flow.cell_states))["memory_bytes"],
                     *(("n", n) if n is not None else ("radius", radius)),
                     f"{self.n_rho} x {self.n_phi} bed cells")
        self.drho = drho
        self.dphi = _TWO_PI / self.n_phi
        self.rho_edges = np.arange(self.n_rho + 1) * drho
        self.rho = 0.5 * (self.rho_edges[1:] + self.rho_edges[:-1])
        self.cell_area = 0.5 * (self.rho_edges[1:] ** 2 - self.rho_edges[:-1] ** 2) * self.dphi
        self.a0 = np.arccos(np.clip(e / self.rho, -1.0, 1.0))
        self._build_crossings()
        self.layer_volume = self.surface_layer * self.ds
        self._table = mixture.collision_table(theta_max=THETA_MAX)

        # ---- initial bed and store
        phi_cells = self._initial_phi(initial, *self._lab_of_cells(0.0))
        inside = np.array([[arc_inside(j * self.dphi, self.dphi, 0.0, self.a0[i])
                            for j in range(self.n_phi)] for i in range(self.n_rho)])
        full = inside / self.dphi * self.cell_area[:, None]
        self.vol1 = np.ascontiguousarray(full * phi_cells)
        self.vol2 = np.ascontiguousarray(full - self.vol1)
        xs, ys = self._lab_of_chord(self.s, 0.5 * h0)
        phi_store = self._initial_phi(initial, xs, ys)
        tot = h0 * self.ds
        lay = min(self.layer_volume, tot)
        self.lay1 = phi_store * lay
        self.lay2 = lay - self.lay1
        self.sub1 = phi_store * (tot - lay)
        self.sub2 = (tot - lay) - self.sub1
        # the rolling layer starts as the steady flow (_steady_layer), taken from the store
        # (the exchange is proportional to R: a bed with R = 0 would never start flowing)
        R0 = np.minimum(self._steady_layer(), 0.9 * h0)
        self.R1 = R0 * phi_store
        self.R2 = R0 - self.R1
        take = R0 * self.ds
        frac = take / (self.sub1 + self.sub2 + self.lay1 + self.lay2)
        for arr in (self.sub1, self.sub2, self.lay1, self.lay2):
            arr *= 1.0 - frac
        self.t, self.steps, self.wall_time = 0.0, 0, 0.0
        self._initial_totals = self.totals()
        self._writers = {}
        self._fl = self._flow_params()
        self._start_flow_state()

    # ---------------------------------------------------------------- flow law
    def _mean_layer(self, c):
        """The mean over the chord ``[-c, c]`` of the steady layer of the flow law: ``Omega
        c^2 / (3 v)`` (thin), ``(pi / 4) c sqrt(Omega / shear)`` (thick)."""
        if self.flow.thick:
            return 0.25 * math.pi * c * math.sqrt(self.omega / self.flow.shear_rate)
        return self.omega * c * c / (3.0 * self.mixture.v)

    def _steady_layer(self, s=None):
        """The steady rolling layer of the flow law at s (default the cell centres):
        ``q / v`` (thin) or ``sqrt(2 q / shear)`` (thick), ``q = Omega (c^2 - s^2) / 2``
        (docs/model.md, sections 5.3 and 6.10)."""
        s = self.s if s is None else np.asarray(s, dtype=float)
        c = self.c
        if self.flow.thick:
            return np.sqrt(np.maximum(self.omega * (c * c - s ** 2), 0.0)
                           / self.flow.shear_rate)
        return self.omega * (c * c - s ** 2) / (2.0 * self.mixture.v)

    def _flow_params(self):
        """The flow law for the compiled step: ``None`` for the paper's law (the thin step,
        bit for bit), else ``(thick, shear rate, exchange depth, stop angle (radians, -1:
        none), floor speed)`` (:func:`~fipy_granular.numerics.stepping.drum_floor_speed`)."""
        fl = self.flow
        if fl.is_paper:
            return None
        stop = -1.0 if fl.stop_angle is None else math.radians(fl.stop_angle)
        start = -1.0 if fl.start_angle is None else math.radians(fl.start_angle)
        speed = 0.0 if fl.percolation_speed is None else float(fl.percolation_speed)
        return (fl.thick, float(fl.shear_rate), float(fl.exchange_depth), stop,
                drum_floor_speed(self.omega, self.c, self.mixture.v, fl.thick, fl.shear_rate),
                speed, start)

    def _start_flow_state(self):
        """The flow law's per-cell state (docs/model.md, sections 6.10.1, 6.10.2 and 6.10.4):
        the rolling layer starts as the steady flow, so ``P1 = R1`` (screened as the paper's
        instant screening) and every cell ``flowing``.  Only those the law uses are
        checkpointed (:attr:`~fipy_granular.physics.flow.FlowLaw.cell_states`)."""
        self.P1 = np.maximum(self.R1, 0.0)
        self.flowing = np.ones(self.n)
        self._cell_states = {name: getattr(self, name) for name in self.flow.cell_states}

    # ---------------------------------------------------------------- geometry
    def _build_crossings(self):
        """Which columns each ring feeds (rising side) and is filled from (falling side)."""
        e, ds, c, n = self.e, self.ds, self.c, self.n
        edges = -c + np.arange(n + 1) * ds
        up = [[], [], []]
        dn = [[], [], []]
        up_ptr, dn_ptr = [0], [0]
        for i in range(self.n_rho):
            lo2 = max(self.rho_edges[i] ** 2 - e * e, 0.0)
            hi2 = min(max(self.rho_edges[i + 1] ** 2 - e * e, 0.0), c * c)
            if 0.0 < self.a0[i] < math.pi and hi2 > lo2:
                for side, store in ((1.0, up), (-1.0, dn)):
                    for k in range(n):
                        a, b = sorted((side * edges[k], side * edges[k + 1]))
                        if b <= 0.0:
                            continue
                        a2, b2 = max(max(a, 0.0) ** 2, lo2), min(b * b, hi2)
                        if b2 > a2:
                            store[0].append(k)
                            store[1].append((b2 - a2) / (hi2 - lo2))
            up_ptr.append(len(up[0]))
            dn_ptr.append(len(dn[0]))
        self._up = (np.array(up_ptr, dtype=np.int64), np.array(up[0], dtype=np.int64),
                    np.array(up[1], dtype=float))
        self._dn = (np.array(dn_ptr, dtype=np.int64), np.array(dn[0], dtype=np.int64),
                    np.array(dn[1], dtype=float))

    def _frame(self):
        b = self.beta
        return np.array([math.cos(b), math.sin(b)]), np.array([-math.sin(b), math.cos(b)])

    def _lab_of_chord(self, s, z):
        """Lab coordinates of the point at s along the chord and z above it."""
        t, nn = self._frame()
        s = np.asarray(s, dtype=float)
        z = np.asarray(z, dtype=float) * np.ones_like(s)
        return (-self.e + z) * nn[0] + s * t[0], (-self.e + z) * nn[1] + s * t[1]

    def _lab_of_cells(self, t):
        """Lab coordinates of the polar cell centres at time t, arrays (n_rho, n_phi)."""
        b = (np.arange(self.n_phi) + 0.5) * self.dphi
        ang = b[None, :] + self.omega * t + self.beta - 0.5 * math.pi
        return self.rho[:, None] * np.cos(ang), self.rho[:, None] * np.sin(ang)

    def _initial_phi(self, initial, x, y):
        if callable(initial):
            try:
                phi = np.asarray(initial(x, y), dtype=float) * np.ones_like(x)
            except Exception as exc:
                raise ParameterError(f"initial: calling it on arrays x, y failed ({exc})") \
                    from None
            if phi.shape != np.shape(x) or not np.all(np.isfinite(phi)) \
                    or phi.min() < 0.0 or phi.max() > 1.0:
                raise ParameterError("initial: must return finite phi1 in [0, 1], one per point")
            return phi
        return np.full(np.shape(x), INITIAL.check("initial", initial))  # the config's range

    # ------------------------------------------------------------------ state
    @property
    def h(self):
        """Height of the static surface above the reference chord on the surface cells."""
        return (self.sub1 + self.sub2 + self.lay1 + self.lay2) / self.ds

    @property
    def phi1(self):
        """Composition of the static surface layer on the surface cells (NaN where bare)."""
        s = self.lay1 + self.lay2
        return np.divide(self.lay1, s, out=np.full(self.n, np.nan), where=s > 0)

    @property
    def period(self):
        """One rotation, ``2 pi / omega``."""
        return _TWO_PI / self.omega

    @property
    def rotations(self):
        """Rotations turned so far."""
        return self.t / self.period

    @property
    def cells(self):
        """Cells a step updates (the surface cells), for sizing chunks of steps."""
        return self.n

    def flux(self):
        """Rolling flux ``v (R_1 + R_2)`` along the surface at the cells' centres (towards -s).

        The mean of the fluxes through a cell's two faces (each the upwind
        ``v R`` of the cell above it): second order at the centres.  Thin
        flow, steady: ``Omega (c^2 - s^2) / 2``.  The thick law: ``shear R^2 / 2``
        (:func:`~fipy_granular.numerics.stepping.flow_speeds`), the same steady flux.
        """
        if self.flow.thick:
            R = self.R1 + self.R2
            F = 0.5 * self.flow.shear_rate * R * R
            return 0.5 * (F + np.append(F[1:], 0.0))
        F = self.mixture.v * (self.R1 + self.R2)
        return 0.5 * (F + np.append(F[1:], 0.0))

    def _bed_totals(self):
        return (float(self.vol1.sum() + self.sub1.sum() + self.lay1.sum()),
                float(self.vol2.sum() + self.sub2.sum() + self.lay2.sum()))

    def totals(self):
        """Total volume of each species, bed (polar grid and store) plus rolling."""
        b1, b2 = self._bed_totals()
        return (b1 + float(self.R1.sum()) * self.ds, b2 + float(self.R2.sum()) * self.ds)

    def voids(self):
        """Volume missing from bed cells below the chord (cells entered with an empty store)."""
        rot = self.omega * self.t
        inside = np.array([[arc_inside(j * self.dphi, self.dphi, rot, self.a0[i])
                            for j in range(self.n_phi)] for i in range(self.n_rho)])
        full = inside / self.dphi * self.cell_area[:, None]
        return float(np.maximum(full - self.vol1 - self.vol2, 0.0).sum())

    def mass_balance(self):
        """Per species: poured (0: a closed drum), rolling, deposited, and the relative residual.

        ``deposited`` is the bed's volume (polar grid and store) minus the
        species' initial total (bed and the initial rolling layer), so
        ``relative_residual = (poured - rolling - deposited) / initial total``
        is the relative change of the species' total volume: zero to round-off.
        """
        out = {}
        bed = self._bed_totals()
        for a, R in enumerate((self.R1, self.R2)):
            rolling = float(R.sum()) * self.ds
            deposited = bed[a] - self._initial_totals[a]
            scale = max(self._initial_totals[a], 1e-300)
            out[f"species{a + 1}"] = dict(poured=0.0, rolling=rolling, deposited=deposited,
                                          relative_residual=(-rolling - deposited) / scale)
        return out

    # -------------------------------------------------------------- reading
    def _cell_phi(self):
        tot = self.vol1 + self.vol2
        return np.divide(self.vol1, tot, out=np.full(tot.shape, np.nan),
                         where=tot > 1e-9 * self.cell_area[:, None])

    def bed_phi1(self, n=200):
        """phi_1 of the bed on an n x n lab-frame grid over the disk.

        Returns
        -------
        x, y : ndarray, shape (n,)
            Cell centres (axis at the origin).
        phi1 : ndarray, shape (n, n)
            Row index along y; NaN outside the bed (air, outside the disk).
            Below the chord: the polar cell at that point; above it, within
            the store: the surface layer's or the store's composition.
        """
        from .output import bed_phi1
        return bed_phi1(self, n)

    def segregation_index(self):
        """Intensity of segregation of the bed: 0 mixed, 1 fully separated.

        ``I = sqrt(<(phi - <phi>)^2> / (<phi> (1 - <phi>)))`` over the cells of
        the polar bed grid, weighted by their grain volume, ``<phi>`` the
        bed's mean phi_1 (Danckwerts' intensity of segregation at the grid's
        resolution).  A uniform bed gives 0, a bed of pure cells 1.
        """
        w = (self.vol1 + self.vol2).ravel()
        phi = self._cell_phi().ravel()
        ok = np.isfinite(phi) & (w > 0)
        w, phi = w[ok], phi[ok]
        if not w.size:  # no grains in the bed grid
            return math.nan
        mean = float(np.sum(w * phi) / np.sum(w))
        if mean <= 0.0 or mean >= 1.0:
            return 0.0
        var = float(np.sum(w * (phi - mean) ** 2) / np.sum(w))
        return math.sqrt(var / (mean * (1.0 - mean)))

    # ------------------------------------------------------------- stepping
    def advance(self, t_end, max_steps=2**62):
        """Step until ``t_end`` (landing on it) or ``max_steps`` steps; returns the steps taken."""
        t_end = float(t_end)
        start = time.perf_counter()
        mix = self.mixture
        args = (self.vol1, self.vol2, self.sub1, self.sub2, self.lay1, self.lay2, self.R1,
                self.R2, self.a0, self.cell_area, *self._up, *self._dn, self._table, THETA_MAX,
                mix.lam, self.ds, mix.v, mix.gamma, self.omega, self.e, self.beta, self.slide,
                self.advect_store, self.cfl, self.gamma_dt, self.layer_volume, self.t, t_end,
                int(max_steps))
        if self.stepping == "fast":
            fl = (False, False, 1.0, math.inf, -1.0, mix.v, 0.0, -1.0) if self._fl is None \
                else (True,) + self._fl
            args = args[:27] + (self.fast_cfl, self.fast_uphill) + args[29:]
            t, steps, status, where = drum_advance_fast(*args, *fl, self.P1, self.flowing)
        elif self._fl is None:  # the paper's law: the thin step, bit for bit
            t, steps, status, where = drum_advance(*args)
        else:
            t, steps, status, where = drum_advance_flow(*args, *self._fl, self.P1,
                                                        self.flowing)
        self.t = t
        self.steps += steps
        self.wall_time += time.perf_counter() - start
        if status == BROKEN:
            low = (f"fast_uphill (now {self.fast_uphill:g})" if self.stepping == "fast" else
                   f"cfl (now {self.cfl:g}) or gamma_dt (now {self.gamma_dt:g})")
            raise SimulationError(f"the drum's state turned non-finite or negative in surface "
                                  f"cell {where} at t = {self.t:.6g} (step {self.steps}): lower "
                                  f"{low}")
        return steps

    def run(self, rotations=None, until=None, output=None, every=None, progress=None,
            on_frame=None, overwrite=False):
        """Turn the drum ``rotations`` times (or until time ``until``), landing exactly there.

        Time is owned by a :class:`~fipy_granular.run.controller.Controller`, as
        in :meth:`fipy_granular.numerics.state.SurfaceOnDeposit.run`.

        Parameters
        ----------
        rotations : float, optional
            Rotations from t = 0 (the end time is ``rotations 2 pi / omega``).
        until : float, optional
            End time instead of ``rotations``.
        output : str or Path, optional
            Directory for the ParaView series (``bed.pvd``, ``surface.pvd``).
        every : float, optional
            Simulated time between frames (default ``until / 20``).
        progress, on_frame, overwrite
            As :meth:`fipy_granular.numerics.state.SurfaceOnDeposit.run`.

        Returns
        -------
        Drum
            ``self``.
        """
        from ...io.vtk import series_for
        from ...run.drive import run_to
        if (rotations is None) == (until is None):
            raise ParameterError(f"rotations = {quote(rotations)}, until = {quote(until)}: give "
                                 "exactly one")
        if rotations is not None:  # the config's range (.sizes)
            until = ROTATIONS.check("rotations", rotations) * self.period
        writer = None if output is None else series_for(self._writers, output, overwrite)
        write = None if writer is None else (
            lambda m: writer.write_datasets(m.t, m.frame_datasets()))
        return run_to(self, until, every, write, progress, on_frame)

    def frame_datasets(self):
        """A frame of the ParaView series (:func:`.output.datasets`)."""
        from .output import datasets
        return datasets(self)
