"""Steady filling of a cylindrical silo fed through a central spout.

Geometry (docs/model.md, sections 5.1-5.2).  A
cylinder of wall radius ``r_w`` is fed through a central spout of radius
``r_s`` with volume rates ``Q_1``, ``Q_2`` (volume per unit time).  The heap is
a cone from ``r_s`` to ``r_w``; grains roll radially outwards at speed ``v``
and those that reach the wall stop there.  In steady filling the static
surface rises uniformly at ``w``, ``dh/dt = w``.

Derivation
----------
Write ``F_a(r) = 2 pi r v R_a`` for the radial flux of rolling species ``a``
through the circle of radius ``r`` and ``F = F_1 + F_2``.  In steady state
``dR_a/dt = 0``, so the rolling-layer balance of species ``a`` over the ring
``[r, r + dr]`` (eq. dot_R in axisymmetric form: what leaves minus what
enters equals what the static phase gives to the rolling phase) is

    dF_a/dr = 2 pi r Gamma_a .                                          (1)

The static phase just below the surface keeps ``phi_a dh/dt = -Gamma_a``
(eq. phi) with ``dh/dt = w``:

    Gamma_a = -w phi_a ,   Gamma_1 + Gamma_2 = -w .                     (2)

Summing (1) over ``a`` with (2): ``dF/dr = -2 pi r w``, and ``F(r_w) = 0``
(nothing leaves through the wall) gives

    F(r) = pi w (r_w^2 - r^2),   R(r) = w (r_w^2 - r^2) / (2 v r),

exactly, and ``F(r_s) = pi w (r_w^2 - r_s^2) = Q_1 + Q_2`` fixes ``w``.  Species
1 alone: ``dF_1/dr = -2 pi r w phi_1 = phi_1 dF/dr``, so the composition laid
down is

    phi_1 = dF_1/dF = d(f F)/dF = f + F df/dF ,   f = R_1 / R = F_1 / F.

With ``u = r_w^2 - r^2`` (``F = pi w u`` is proportional to ``u``),
``F df/dF = u df/du`` and

    u df/du = phi_1 - f ,   f(u_s) = Q_1 / (Q_1 + Q_2),   u_s = r_w^2 - r_s^2.

The 2-D cell has ``F = v R = w x`` so there ``u`` is ``x`` (and ``u_s`` is ``L``).

Local closure.  Dividing (2) by ``R`` with ``Gamma = M . (R_1, R_2)`` (eqs. M,
E1) gives at each point the same two equations as in the 2-D cell with
``v/x`` replaced by ``w/R``:

    theta = theta_1(phi_2) f + theta_2(phi_1) (1 - f) - w/(gamma R),
    phi_1 = f (x_1 + w/R + gamma psi_12 (1 - f)) / (x_1 f + x_2 (1 - f) + w/R),

(sum equation, then species 1: ``gamma (theta - theta_1) = -gamma psi_12 (1-f)
- w/R`` substituted into ``M_11 f + M_12 (1 - f) = -(w/R) phi_1``).  Here

    w/R = 2 v r / (r_w^2 - r^2),

which does not depend on ``w``: the compositions and slope do not depend on
the feed rate, only R scales with it.  :mod:`fipy_granular.physics.steady` solves this
balance point by point with the parameter ``u_2D = (v/x)/gamma``; here it is
called with ``(w/R)/gamma = 2 d r / (r_w^2 - r^2)``, ``d = v/gamma``.

Leading order (``exact=False``: the ``w/R`` terms dropped, valid where
``w/R << x_a``) the closure is the paper's eqs. theta and phii, the ODE in
``ln u`` is the 2-D one in ``ln x``, and the profile is the 2-D cell's at
``x/L = (r_w^2 - r^2)/(r_w^2 - r_s^2)``.

Where the corrections matter.  ``w/R = 2 v r/u`` is small near the spout
(``~ 2 d r_s / r_w^2``) and grows without bound at the wall (``~ d/(r_w - r)``,
as ``v/x`` at the 2-D wall): the exact profile departs from the leading order
within a few ``d/psi`` of the wall.  There the exact slope falls far below the
repose angles (``theta ~ -d/(r_w - r)`` radians, as in the 2-D cell), the linear
``x_1(theta)`` is cut at zero (about 1.4 d from the wall for case B) and the
composition freezes, ``phi_1 -> f``: the thin-flow model is outside its range
within a grain or two of the wall, in both geometries.  At the axis ``R`` itself diverges as
``1/r`` (the whole feed passes through an ever smaller circle); the thin-flow
model needs ``R`` of a few grains at most, hence a spout of finite radius
(default ``2 d``).

Numerics as in :func:`fipy_granular.physics.steady.steady_fill`: the logit ``y = ln(f
/ (1 - f))`` is integrated in ``s = ln u`` from the spout (DOP853, rtol = atol
= 1e-12), ``dy/ds = (phi_1 - f)/(f (1 - f))``, the canonical fixed point
called one point at a time.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.special import expit

from ..errors import ParameterError, check_flag, check_fraction, check_positive
from .mixture import Mixture
from .steady import _balance, _fixed_point, check_points, power_law_exponent

__all__ = ["CylindricalSteadyProfile", "steady_fill_cylindrical"]


@dataclass
class CylindricalSteadyProfile:
    """A steady filling profile of a cylindrical silo; arrays along ascending r.

    ``r`` radii in ``[r_s, r_w)``; ``R, R1, R2`` rolling thicknesses; ``theta``
    the slope ``-dh/dr`` (radians; the grains roll outwards, so as in docs/model.md, section 5.2,
    the driving slope is positive downhill along the flow); ``phi1, phi2`` the
    composition laid at ``r``; ``f = R1/R``; ``u = r_w^2 - r^2``.
    ``w`` the rise rate, ``flux = Q_1 + Q_2 = pi w (r_w^2 - r_s^2)``.
    """

    r: np.ndarray
    R: np.ndarray
    R1: np.ndarray
    R2: np.ndarray
    theta: np.ndarray
    phi1: np.ndarray
    phi2: np.ndarray
    f: np.ndarray
    u: np.ndarray
    radius: float
    spout_radius: float
    feed_fraction: float
    w: float
    flux: float
    exact: bool
    eta: float
    mixture: Mixture = field(repr=False)

    @property
    def x_over_L(self):
        """The equivalent 2-D position ``(r_w^2 - r^2)/(r_w^2 - r_s^2)`` (leading order)."""
        rw, rs = self.radius, self.spout_radius
        return self.u / ((rw - rs) * (rw + rs))

    def to_dict(self):
        """Plain lists and numbers, for JSON."""
        out = {k: getattr(self, k).tolist() for k in
               ("r", "R", "R1", "R2", "theta", "phi1", "phi2")}
        out.update(radius=self.radius, spout_radius=self.spout_radius,
                   feed_fraction=self.feed_fraction, w=self.w, flux=self.flux,
                   exact=self.exact, eta=self.eta)
        return out


def _check_r(r, rs, rw):
    r = np.asarray(r, dtype=float)
    if r.ndim != 1 or r.size < 1:
        raise ParameterError(f"r: must be a 1-D array of radii (got shape {r.shape})")
    ok = np.isfinite(r) & (r >= rs * (1 - 1e-12)) & (r < rw)
    if not np.all(ok):
        raise ParameterError(f"r = {float(r[~ok][0])!r}: radii must lie in [spout_radius, radius)")
    if np.any(np.diff(r) <= 0):
        raise ParameterError("r: radii must be strictly ascending")
    return r


def steady_fill_cylindrical(mixture, radius, feed_fraction, r=None, exact=True,
                            spout_radius=None, points=1000, rise_rate=None, flux=None):
    """The steady filling of a cylindrical silo fed at its axis.

    Parameters
    ----------
    mixture : Mixture
    radius : float
        Wall radius ``r_w`` (length unit of ``v / gamma``).
    feed_fraction : float
        ``Q_1 / (Q_1 + Q_2)``, in [0, 1].
    r : array_like, optional
        Ascending radii in ``[spout_radius, radius)``; default ``points``
        equal steps from ``r_s`` (included) towards ``r_w`` (excluded: there
        ``R = 0``, as :func:`~fipy_granular.physics.steady.steady_fill` excludes x = 0).
    exact : bool
        Keep the ``w/R = 2 v r/(r_w^2 - r^2)`` terms; ``False`` gives the
        leading order (the 2-D cell's profile at ``x/L = u/u_s``).
    spout_radius : float, optional
        ``r_s``; default ``2 d`` (``d = v/gamma``).  ``R ~ 1/r`` diverges at
        the axis, so the spout must be finite; two grains keep ``R(r_s)``
        finite yet leave the heap almost the whole cylinder.
    points : int
        Number of default radii.
    rise_rate, flux : float, optional
        At most one of them: the rise rate ``w`` or the total feed
        ``Q = Q_1 + Q_2 = pi w (r_w^2 - r_s^2)`` (volume per unit time).
        Default: the feed per unit length of the spout's rim equals
        :func:`~fipy_granular.physics.steady.steady_fill`'s default influx ``J = 1``
        (``Q = 2 pi r_s``, ``w = 2 r_s / (r_w^2 - r_s^2)``), so the rolling
        layer enters the heap as thick as in the default 2-D cell,
        ``R(r_s) = J / v``, and is thinner everywhere else (R is largest at
        the spout; the thin-flow model wants it of a few grains at most).
        Only ``R`` depends on it: w/R, the slope and the compositions do not.

    Returns
    -------
    CylindricalSteadyProfile
    """
    if not isinstance(mixture, Mixture):
        raise ParameterError(f"mixture = {mixture!r}: must be a fipy_granular.Mixture")
    rw = check_positive("radius", radius)
    f0 = check_fraction("feed_fraction", feed_fraction)
    exact = check_flag("exact", exact)
    g, v = mixture.gamma, mixture.v
    rs = 2.0 * mixture.grain_size if spout_radius is None else \
        check_positive("spout_radius", spout_radius)
    if rs >= rw:
        raise ParameterError(f"spout_radius = {rs!r}: must be smaller than radius = {rw!r}")
    us = (rw - rs) * (rw + rs)
    if rise_rate is not None and flux is not None:
        raise ParameterError("rise_rate, flux: give at most one of them")
    if flux is not None:
        Q = check_positive("flux", flux)
        w = Q / (math.pi * us)
    else:
        w = 2.0 * rs / us if rise_rate is None else check_positive("rise_rate", rise_rate)
        Q = math.pi * w * us
    if r is None:
        points = check_points("points", points)
        r = rs + (rw - rs) * np.arange(points) / points
    r = _check_r(r, rs, rw)
    u = (rw - r) * (rw + r)           # no cancellation near the wall
    s = np.log(u)
    s0 = math.log(us)
    d = v / g

    def ucode(rr, uu):                # (w/R)/gamma, the parameter of steady._balance
        return 2.0 * d * rr / uu if exact else 0.0 * uu

    if 0.0 < f0 < 1.0:
        y0 = math.log(f0) - math.log1p(-f0)

        def wr_of_s(si):
            ui = math.exp(si)
            return ucode(math.sqrt(max(rw * rw - ui, 0.0)), ui)

        if mixture.kind == "canonical":
            t11, t22, t12, t21 = mixture.angles
            args = (t11, t22, t12, t21, g, mixture.x0, mixture.dx12, mixture.lam)
            buf = np.zeros((5, 1))

            def rhs(si, y):
                buf[0, 0], buf[1, 0] = expit(y[0]), expit(-y[0])
                buf[2, 0] = wr_of_s(si)
                if _fixed_point(*args, buf[0], buf[1], buf[2], buf[3], 1e-14, 200, buf[4]) >= 0:
                    raise RuntimeError("steady balance did not converge (canonical fixed point)")
                return [buf[3, 0]]
        else:
            def rhs(si, y):
                _, rr = _balance(mixture, expit(y[0]), expit(-y[0]), wr_of_s(si))
                return [float(np.asarray(rr).ravel()[0])]

        s_end = min(s.min(), s0)
        if s_end < s0:
            sol = solve_ivp(rhs, (s0, s_end), [y0], method="DOP853",
                            rtol=1e-12, atol=1e-12, dense_output=True)
            if not sol.success:
                raise RuntimeError(f"steady profile integration failed: {sol.message}")
            y = sol.sol(np.minimum(s, s0))[0]
        else:
            y = np.full(s.shape, y0)
        f, fc = expit(y), expit(-y)
    else:
        f = np.full(r.shape, f0)
        fc = 1.0 - f
    theta, rr = _balance(mixture, f, fc, ucode(r, u))
    theta = np.broadcast_to(theta, r.shape).astype(float)
    rr = np.broadcast_to(rr, r.shape)
    R = w * u / (2.0 * v * r)
    return CylindricalSteadyProfile(
        r=r, R=R, R1=f * R, R2=fc * R, theta=theta, phi1=f * (1.0 + fc * rr),
        phi2=fc * (1.0 - f * rr), f=f, u=u, radius=rw, spout_radius=rs, feed_fraction=f0,
        w=w, flux=Q, exact=exact, eta=power_law_exponent(mixture), mixture=mixture)
