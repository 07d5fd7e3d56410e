"""Steady filling of a 2-D silo (section "Segregation in the filling of a silo").

The surface rises uniformly at ``w = J / L``; with ``R(0) = 0`` the rolling
phase is ``R = w x / v`` exactly.  With ``f = R_1 / R`` the steady balance
``Gamma_a = -w phi_a`` (eqs. phi, dot_R) gives, at each x, the slope theta
and the static composition phi_1 as functions of f, and
``x df/dx = phi_1 - f`` (from ``v dR_1/dx = w phi_1``).

We integrate the logit ``y = ln(f / (1 - f))`` in ``s = ln x`` from the pour
point ``f(L) = J_1 / J``: writing ``phi_1 = f (1 + (1 - f) r)``,

    dy/ds = r = [x_1 - x_2 e + gamma psi_12 e / S + (v/x)(1 - e) / S] / D,
    D = x_1 f + x_2 (1 - f) e + v/x,   S = f + (1 - f) e,   e = exp(-lambda f),

which has no cancellation as f -> 0 or 1 (so the power law of eq. fit is
resolved down to x = 1e-30 L).  Without percolation this is docs/model.md's (section 4.5)
``phi_1 = f (x_1 + v/x + gamma psi_12 (1-f)) / (x_1 f + x_2 (1-f) + v/x)``;
dropping the ``v/x`` terms gives the paper's leading order (eqs. theta, phii).
"""

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from .._jit import njit
from scipy.integrate import solve_ivp
from scipy.special import expit

from ..errors import ParameterError, check_count, check_flag, check_fraction, check_positive
from .mixture import Mixture

__all__ = ["SteadyProfile", "steady_fill", "power_law_exponent", "power_law", "PowerLaw",
           "fit_power_law",
           "local_exponent", "minimal_model_profile"]


@dataclass
class SteadyProfile:
    """A steady filling profile; arrays along ascending x (theta in radians)."""

    x: np.ndarray
    R: np.ndarray
    R1: np.ndarray
    R2: np.ndarray
    theta: np.ndarray
    phi1: np.ndarray
    phi2: np.ndarray
    f: np.ndarray
    length: float
    feed_fraction: float
    w: float
    exact: bool
    eta: float
    mixture: Mixture = field(repr=False)

    def to_dict(self):
        """Plain lists and numbers, for JSON."""
        out = {k: getattr(self, k).tolist() for k in
               ("x", "R", "R1", "R2", "theta", "phi1", "phi2")}
        out.update(length=self.length, feed_fraction=self.feed_fraction, w=self.w,
                   exact=self.exact, eta=self.eta)
        return out


# ---------------------------------------------------------------- local balance
@njit(cache=True)
def _fixed_point(t11, t22, t12, t21, g, x0, dx, lam, f, fc, u, r, tol, maxiter, theta):
    """The canonical steady balance point by point (see :func:`_balance_canonical`).

    ``r`` holds the starting guesses and receives the solutions; returns the
    index of a point that did not converge, or -1.
    """
    for i in range(f.shape[0]):
        e = math.exp(-lam * f[i]) if lam > 0.0 else 1.0
        G = fc[i] * e
        S = f[i] + G
        ri = r[i]
        done = False
        for _ in range(maxiter):
            p = f[i] * (1.0 + fc[i] * ri)
            q = fc[i] * (1.0 - f[i] * ri)
            th1 = t11 + (t12 - t11) * q
            th2 = t22 + (t21 - t22) * p
            th = (th1 * f[i] + th2 * G - u[i]) / S
            x1_lin = 0.5 * g * (th - t11) + x0
            x1 = max(x1_lin, 0.0)
            x2 = max(x1_lin - dx, 0.0)
            D = x1 * f[i] + x2 * G + g * u[i]
            r_new = (x1 - x2 * e + g * (th1 - th2) * e / S + g * u[i] * (1.0 - e) / S) / D
            converged = abs(r_new - ri) <= tol * (1.0 + abs(r_new))
            ri = r_new
            theta[i] = th
            if converged:
                done = True
                break
        if not done:
            return i
        r[i] = ri
    return -1


def _balance_canonical(mix, f, fc, u, tol=1e-14, maxiter=200, r0=0.0):
    """Solve the steady balance at each point for a canonical mixture.

    Parameters: ``f`` and ``fc = 1 - f`` (both given, for precision near 0
    and 1), ``u = v / (gamma x)`` (0 for the leading order).  Returns
    ``(theta, r)`` with ``phi_1 = f (1 + fc r)``.  The generalised angles and
    ``x_a(theta)`` depend weakly on phi, so a fixed point converges fast;
    ``r0`` is the starting guess (the previous point's r along an integration).
    """
    f, fc, u, r = (np.array(a, dtype=float) for a in np.broadcast_arrays(f, fc, u, r0))
    shape = f.shape
    f, fc, u, r = (np.ascontiguousarray(a.ravel()) for a in (f, fc, u, r))
    theta = np.empty_like(f)
    t11, t22, t12, t21 = mix.angles
    bad = _fixed_point(t11, t22, t12, t21, mix.gamma, mix.x0, mix.dx12, mix.lam, f, fc, u, r,
                       tol, maxiter, theta)
    if bad >= 0:
        raise RuntimeError(f"steady balance did not converge at point {bad} (canonical "
                           "fixed point)")
    return theta.reshape(shape), r.reshape(shape)


def _balance_general(mix, f, fc, u, tol=1e-13, maxiter=60):
    """Solve the steady balance for any collision functions by Newton's method.

    Unknowns theta and r (``phi_1 = f (1 + fc r)``); equations: the sum
    ``E_1 f + E_2 (1-f) e = -v/x`` (eq. w=) and the species-1 balance
    ``M_11 f + M_12 (1-f) e = -(v/x) phi_1``, both divided by gamma.
    """
    f = np.atleast_1d(np.asarray(f, dtype=float))
    fc = np.atleast_1d(np.asarray(fc, dtype=float))
    u = np.broadcast_to(np.asarray(u, dtype=float), f.shape)
    g = mix.gamma
    e = np.exp(-mix.lam * f)
    G = fc * e
    t11, t22, _, _ = mix.angles

    def residual(theta, r):
        p = f * (1.0 + fc * r)
        q = fc * (1.0 - f * r)
        c = mix.collision(theta)
        E1 = c["d1"] * p + (c["x1"] - c["z1"]) * q
        E2 = c["d2"] * q + (c["x2"] - c["z2"]) * p
        M11 = c["d1"] * p - c["z1"] * q
        M12 = c["x2"] * p
        return (E1 * f + E2 * G) / g + u, (M11 * f + M12 * G) / g + u * p

    theta = np.full(f.shape, 0.5 * (t11 + t22))
    r = np.zeros(f.shape)
    h = 1e-7
    for _ in range(maxiter):
        F1, F2 = residual(theta, r)
        a1, a2 = residual(theta + h, r)
        b1, b2 = residual(theta, r + h)
        J11, J21 = (a1 - F1) / h, (a2 - F2) / h
        J12, J22 = (b1 - F1) / h, (b2 - F2) / h
        det = J11 * J22 - J12 * J21
        dth = (F1 * J22 - F2 * J12) / det
        dr = (J11 * F2 - J21 * F1) / det
        theta, r = theta - dth, r - dr
        if np.all(np.abs(dth) < tol) and np.all(np.abs(dr) <= tol * (1.0 + np.abs(r))):
            return theta, r
    raise RuntimeError("steady balance did not converge (general Newton)")


def _balance(mix, f, fc, u, r0=0.0):
    if mix.kind == "canonical":
        return _balance_canonical(mix, f, fc, u, r0=r0)
    return _balance_general(mix, f, fc, u)


# ---------------------------------------------------------------- the profile
#: most positions of a steady profile (the API's ``points`` and the CLI's ``--points``)
MAX_POINTS = 10**6


def check_points(name, points):
    """``points`` as an int in [1, :data:`MAX_POINTS`], else a one-line ParameterError."""
    points = check_count(name, points, 1)
    if points > MAX_POINTS:
        raise ParameterError(f"{name} = {points}: must lie in [1, {MAX_POINTS}]")
    return points


def _check_x(x, length):
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 1:
        raise ParameterError(f"x: must be a 1-D array of positions (got shape {x.shape})")
    if not np.all(np.isfinite(x)) or np.any(x <= 0) or np.any(x > length * (1 + 1e-12)):
        bad = x[~(np.isfinite(x) & (x > 0) & (x <= length * (1 + 1e-12)))][0]
        raise ParameterError(f"x = {bad!r}: positions must lie in (0, length]")
    if np.any(np.diff(x) <= 0):
        raise ParameterError("x: positions must be strictly ascending")
    return x


def steady_fill(mixture, length, feed_fraction, x=None, exact=True, flux=1.0, points=1000):
    """The steady filling of a silo of width ``length`` (section "Segregation ...").

    Parameters
    ----------
    mixture : Mixture
    length : float
        Silo width L (same length unit as ``v / gamma``).
    feed_fraction : float
        ``J_1 / (J_1 + J_2)``, in [0, 1].
    x : array_like, optional
        Ascending positions in (0, L]; default ``points`` equal steps up to L.
    exact : bool
        Keep the ``v/x`` terms (docs/model.md, section 4.2); ``False`` gives the paper's
        leading order (eqs. theta, phii), which depends on x/L only.
    flux : float
        Total influx ``J = J_1 + J_2`` (sets ``w = J / L`` and the scale of R).

    Returns
    -------
    SteadyProfile
    """
    if not isinstance(mixture, Mixture):
        raise ParameterError(f"mixture = {mixture!r}: must be a fipy_granular.Mixture")
    length = check_positive("length", length)
    f0 = check_fraction("feed_fraction", feed_fraction)
    exact = check_flag("exact", exact)
    flux = check_positive("flux", flux)
    if x is None:
        points = check_points("points", points)
        x = length * np.arange(1, points + 1) / points
    x = _check_x(x, length)
    g, v = mixture.gamma, mixture.v
    w = flux / length
    u_of = (lambda xx: v / (g * xx)) if exact else (lambda xx: 0.0 * xx)
    s = np.log(x)

    if 0.0 < f0 < 1.0:
        y0 = math.log(f0) - math.log1p(-f0)

        if mixture.kind == "canonical":
            # one point at a time straight into the compiled fixed point; the
            # previous solution is the next guess (successive points are close)
            t11, t22, t12, t21 = mixture.angles
            args = (t11, t22, t12, t21, g, mixture.x0, mixture.dx12, mixture.lam)
            buf = np.zeros((5, 1))

            def rhs(si, y):
                buf[0, 0], buf[1, 0] = expit(y[0]), expit(-y[0])
                buf[2, 0] = v / (g * math.exp(si)) if exact else 0.0
                if _fixed_point(*args, buf[0], buf[1], buf[2], buf[3], 1e-14, 200, buf[4]) >= 0:
                    raise RuntimeError("steady balance did not converge (canonical fixed point)")
                return [buf[3, 0]]
        else:
            def rhs(si, y):
                _, r = _balance(mixture, expit(y[0]), expit(-y[0]), u_of(math.exp(si)))
                return [float(np.asarray(r).ravel()[0])]

        s_end = min(s[0], math.log(length))
        if s_end < math.log(length):
            sol = solve_ivp(rhs, (math.log(length), s_end), [y0], method="DOP853",
                            rtol=1e-12, atol=1e-12, dense_output=True)
            if not sol.success:
                raise RuntimeError(f"steady profile integration failed: {sol.message}")
            y = sol.sol(np.minimum(s, math.log(length)))[0]
        else:
            y = np.full(s.shape, y0)
        f, fc = expit(y), expit(-y)
    else:
        f = np.full(x.shape, f0)
        fc = 1.0 - f
    theta, r = _balance(mixture, f, fc, u_of(x))
    theta = np.broadcast_to(theta, x.shape).astype(float)
    r = np.broadcast_to(r, x.shape)
    R = w * x / v
    return SteadyProfile(x=x, R=R, R1=f * R, R2=fc * R, theta=theta,
                         phi1=f * (1.0 + fc * r), phi2=fc * (1.0 - f * r), f=f,
                         length=length, feed_fraction=f0, w=w, exact=exact,
                         eta=power_law_exponent(mixture), mixture=mixture)


@dataclass(frozen=True)
class PowerLaw:
    """Which species vanishes at the wall, and how (see :func:`power_law`).

    Attributes
    ----------
    species : int or None
        1 or 2, the species whose share ``R_a/R`` of the rolling phase (and
        of the deposit, eq. fit) tends to 0 at the wall x -> 0; None if
        neither does.
    eta : float
        Exponent of the power law of the vanishing species: ``R_1/R ~ A
        x^eta`` (species 1) or ``R_2/R ~ A' x^eta`` (species 2), always >= 0;
        NaN when no species vanishes (0 when nothing segregates).
    f_star : float
        The interior composition ``f* = R_1/R`` where xi vanishes (the
        attractor of the mixed case, the watershed of the bistable one), NaN
        when there is none.
    case : str
        One of ``"species 1 vanishes"``, ``"species 2 vanishes"``,
        ``"neither vanishes: f -> f*"``, ``"both ends attract: the feed decides"``,
        ``"no segregation: xi = 0"`` or ``"pure feed"``.
    xi0, xi1 : float
        The rates that decide (1/time): ``xi(0) = gamma psi_12(0) + Delta x_12``
        taken at theta_22, and ``xi(1)`` taken at theta_11 (with percolation,
        ``gamma psi_12(1) e + x_1 - x_2 e``, ``e = exp(-lambda)``).
    """

    species: Optional[int]
    eta: float
    f_star: float
    case: str
    xi0: float
    xi1: float


def _end_rates(mixture):
    """``(xi0, x2_0, xi1, x1_1)``: xi and the cross rate at the two ends f -> 0 and f -> 1.

    f -> 0: phi_1 -> 0, theta -> theta_22 and no screening; the logit slope
    ``d ln(f/(1-f)) / d ln x -> xi0 / x_2(theta_22)``.  f -> 1: phi_1 -> 1,
    theta -> theta_11, screening ``e = exp(-lambda)``; the slope tends to
    ``xi1 / x_1(theta_11)``.
    """
    t11, t22, _, _ = mixture.angles
    c = mixture.collision(t22)
    xi0 = mixture.gamma * float(mixture.psi12(0.0)) + float(c["x1"] - c["x2"])
    x2_0 = float(c["x2"])
    c = mixture.collision(t11)
    e = math.exp(-mixture.lam)
    xi1 = mixture.gamma * float(mixture.psi12(1.0)) * e + float(c["x1"] - c["x2"] * e)
    return xi0, x2_0, xi1, float(c["x1"])


def _interior_root(mixture):
    """The f* in (0, 1) where the leading-order logit slope r(f) vanishes (phi_1 = f there)."""
    from scipy.optimize import brentq

    def r(f):
        return float(np.asarray(_balance(mixture, f, 1.0 - f, 0.0)[1]).ravel()[0])
    a, b = 1e-10, 1.0 - 1e-10
    try:
        ra, rb = r(a), r(b)
    except (RuntimeError, ZeroDivisionError, FloatingPointError):
        return math.nan
    if not (math.isfinite(ra) and math.isfinite(rb)) or ra * rb > 0:
        return math.nan
    return float(brentq(r, a, b, xtol=1e-14, rtol=1e-13))


def _ratio(num, den):
    return num / den if den > 0.0 else math.nan


def power_law(mixture, feed_fraction=None):
    """Which species vanishes at the wall, its exponent (eq. fit), or the limit f*.

    Leading order (the ``v/x`` terms dropped, eqs. theta and phii), the
    composition ``f = R_1/R`` obeys ``x df/dx = phi_1 - f``, i.e. with
    ``y = ln(f/(1-f))``, ``dy/d ln x = r(f)`` (see the module docstring).
    Without percolation ``r = xi(phi_1) / (x_1 f + x_2 (1 - f))`` with
    ``xi(phi_1) = gamma psi_12(phi_1) + Delta x_12`` (below eq. phii), so r
    has the sign of xi.  Going down the slope (x decreasing), f moves
    against r: towards 0 where r > 0, towards 1 where r < 0.  The ends
    decide (docs/model.md, section 4.5):

    - ``xi(0) > 0`` and ``xi(1) > 0``: species 1 vanishes, ``R_1/R ~ A x^eta``,
      ``eta = xi(0) / x_2(theta_22)`` (eq. fit);
    - ``xi(0) < 0`` and ``xi(1) < 0``: species 2 vanishes, ``R_2/R ~ A' x^eta``,
      ``eta = -xi(1) / x_1(theta_11)``;
    - ``xi(0) < 0 < xi(1)`` (psi_12 varies with phi_1): neither vanishes; f
      tends to the attractor ``f*`` with ``xi(f*) = 0``; no power law, eta NaN;
    - ``xi(0) > 0 > xi(1)``: both ends attract and ``f*`` separates them.
      The feed ``f(L) = J_1/J`` decides: f never crosses f* (r vanishes
      there, so f* is a fixed point of the flow in ln x), so a feed below f*
      ends at f = 0 (species 1 vanishes, eta as in the first case) and a
      feed above it at f = 1 (species 2 vanishes, eta as in the second); a
      feed at f* stays there.  Without ``feed_fraction``: species None, eta NaN.

    With percolation (lambda > 0) the same holds with r itself: ``xi(0)`` is
    unchanged (no screening as f -> 0) and ``xi(1)`` becomes
    ``gamma psi_12(1) e + x_1 - x_2 e``, ``e = exp(-lambda)``; ``f*`` is the
    root of r (computed from the steady balance, so it includes screening
    and cut rates).  A zero at an end counts with that end's sign of the
    other (exponent 0: a marginal, slower than any power, approach).

    Parameters
    ----------
    mixture : Mixture
    feed_fraction : float, optional
        ``J_1 / (J_1 + J_2)``; decides the bistable case.  A pure feed (0 or
        1) pours one species only: nothing vanishes (case ``"pure feed"``).

    Returns
    -------
    PowerLaw
        ``species``, ``eta``, ``f_star``, ``case`` (and ``xi0``, ``xi1``).
    """
    if not isinstance(mixture, Mixture):
        raise ParameterError(f"mixture = {mixture!r}: must be a fipy_granular.Mixture")
    f0 = None if feed_fraction is None else check_fraction("feed_fraction", feed_fraction)
    xi0, x2_0, xi1, x1_1 = _end_rates(mixture)
    tol = 1e-12 * mixture.gamma
    eta1, eta2 = _ratio(xi0, x2_0), _ratio(-xi1, x1_1)
    if f0 in (0.0, 1.0):
        return PowerLaw(None, math.nan, math.nan, "pure feed", xi0, xi1)
    if abs(xi0) <= tol and abs(xi1) <= tol:
        return PowerLaw(None, 0.0, math.nan, "no segregation: xi = 0", xi0, xi1)
    if xi0 >= -tol and xi1 >= -tol:
        return PowerLaw(1, max(eta1, 0.0), math.nan, "species 1 vanishes", xi0, xi1)
    if xi0 <= tol and xi1 <= tol:
        return PowerLaw(2, max(eta2, 0.0), math.nan, "species 2 vanishes", xi0, xi1)
    f_star = _interior_root(mixture)
    if xi0 < 0.0 < xi1:
        return PowerLaw(None, math.nan, f_star, "neither vanishes: f -> f*", xi0, xi1)
    case = "both ends attract: the feed decides"
    if f0 is None or not math.isfinite(f_star) or abs(f0 - f_star) <= 1e-12:
        return PowerLaw(None, math.nan, f_star, case, xi0, xi1)
    if f0 < f_star:
        return PowerLaw(1, eta1, f_star, case, xi0, xi1)
    return PowerLaw(2, eta2, f_star, case, xi0, xi1)


def power_law_exponent(mixture):
    """Exponent of the power law at the bottom of the slope (eq. fit), signed.

    From :func:`power_law` (which also says which species vanishes):
    species 1 vanishes -> ``eta = xi_12(0) / x_2(theta_22)`` (>= 0,
    ``R_1/R ~ A x^eta``); species 2 vanishes -> ``-eta'``, the negative
    slope of ``ln(R_1/R_2)`` against ``ln x`` there, ``R_2/R ~ x^eta'``,
    ``eta' = -xi_12(1) / x_1(theta_11)``; 0 when nothing segregates; NaN
    when neither species vanishes (f -> f*) or when the feed decides (both
    ends attract: call :func:`power_law` with ``feed_fraction``).
    """
    res = power_law(mixture)
    return -res.eta if res.species == 2 else res.eta


def local_exponent(profile):
    """``d ln phi_1 / d ln x`` along a profile (second-order differences in ln x)."""
    return np.gradient(np.log(profile.phi1), np.log(profile.x))


def fit_power_law(profile, x_max):
    """Fit ``phi_1 = C x^eta`` over ``x <= x_max`` (eq. fit); returns ``(eta_eff, A)``.

    ``A`` is the prefactor of ``R_1/R ~ A x^eta`` implied by eq. fit,
    ``A = C / (1 + xi_12 / x_2(theta_22))``.
    """
    sel = profile.x <= x_max
    if sel.sum() < 2:
        raise ParameterError(f"x_max = {x_max!r}: fewer than two points below it")
    slope, intercept = np.polyfit(np.log(profile.x[sel]), np.log(profile.phi1[sel]), 1)
    mix = profile.mixture
    t22 = mix.angles[1]
    c = mix.collision(t22)
    xi = mix.gamma * float(mix.psi12(0.0)) + float(c["x1"] - c["x2"])
    return float(slope), float(math.exp(intercept) / (1.0 + xi / float(c["x2"])))


def minimal_model_profile(x, length, feed_fraction, eta):
    """Closed-form leading-order profile of the minimal model (docs/model.md, section 4.6).

    ``f = 1 / (1 + ((1 - f_0)/f_0) (x/L)^(-eta))``, ``phi_1 = f (1 + eta (1 - f))``
    with ``eta = gamma psi_12 / m``.  Returns ``(f, phi1)``.
    """
    x = np.asarray(x, dtype=float)
    f0 = check_fraction("feed_fraction", feed_fraction)
    f = 1.0 / (1.0 + ((1.0 - f0) / f0) * (x / length) ** (-eta))
    return f, f * (1.0 + eta * (1.0 - f))
