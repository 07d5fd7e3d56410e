"""Compiled (numba) pieces of the surface-flow discretisation.

One explicit finite-volume scheme on cells of width ``dx`` along the slope
(cell 0 at the wall x = 0, cell n-1 at the pour point x = L), shared by the
compiled loop and by the FiPy formulation in :mod:`.fipy_flow`:

- **Convection** (eq. dot_R): the rolling phase moves downhill at speed v,
  whichever way the surface slopes.  At the face between cells k-1 and k the
  slope ``s = (h_k - h_{k-1}) / dx`` sets the direction: ``s >= 0`` carries
  ``v R_k`` towards -x, ``s < 0`` carries ``v R_{k-1}`` towards +x (upwind).
  The wall and pour-point faces are closed; the influx ``J_a`` enters the
  pour cell as a source ``J_a / dx``.
- **Exchange** (eqs. canonical, dot_h): ``Gamma = M(theta, phi) (R_1, R_2 e)``
  with ``e = exp(-lambda R_1/R)``.  The slope that drives a cell is the
  downhill tangent ``max(s_left, -s_right, 0)`` (the Rouy-Tourin upwinding
  of ``dh/dt = -gamma (theta - theta_r) R``, an advection of h uphill at
  speed ``gamma R``; docs/model.md, section 6.4).  Wall and pour point see a
  zero slope beyond the domain.  ``theta = arctan`` of it, or the tangent
  itself in the small-angle option.
"""

import math

import numpy as np
from numba import njit

__all__ = ["downhill_angle", "exchange_rates", "face_directions", "update_surface",
           "stable_dt", "land_on"]


@njit(cache=True)
def downhill_angle(h, dx, small_angle, out):
    """Upwinded downhill angle of every cell (radians), written into ``out``."""
    n = h.shape[0]
    for i in range(n):
        sl = (h[i] - h[i - 1]) / dx if i > 0 else 0.0
        sr = (h[i + 1] - h[i]) / dx if i < n - 1 else 0.0
        t = max(sl, -sr, 0.0)
        out[i] = t if small_angle else math.atan(t)
    return out


@njit(cache=True)
def exchange_rates(theta, phi1, R1, R2, table, theta_max, lam, G1, G2):
    """Exchange rates ``Gamma_a`` (eq. canonical with percolation) per cell.

    ``table`` holds the six collision functions ``d1, x1, z1, d2, x2, z2`` on
    equal steps of theta in [0, theta_max]; linear interpolation.  Returns
    the largest diagonal rate ``|M_aa|`` met (for the step size).
    """
    n = theta.shape[0]
    m = table.shape[1]
    step = theta_max / (m - 1)
    fastest = 0.0
    for i in range(n):
        pos = min(max(theta[i], 0.0), theta_max) / step
        k = min(int(pos), m - 2)
        w = pos - k
        d1 = table[0, k] * (1.0 - w) + table[0, k + 1] * w
        x1 = table[1, k] * (1.0 - w) + table[1, k + 1] * w
        z1 = table[2, k] * (1.0 - w) + table[2, k + 1] * w
        d2 = table[3, k] * (1.0 - w) + table[3, k + 1] * w
        x2 = table[4, k] * (1.0 - w) + table[4, k + 1] * w
        z2 = table[5, k] * (1.0 - w) + table[5, k + 1] * w
        p1 = phi1[i]
        p2 = 1.0 - p1
        r = R1[i] + R2[i]
        e = math.exp(-lam * R1[i] / r) if (lam > 0.0 and r > 0.0) else 1.0
        r2e = R2[i] * e
        m11 = d1 * p1 - z1 * p2
        m22 = d2 * p2 - z2 * p1
        G1[i] = m11 * R1[i] + x2 * p1 * r2e
        G2[i] = x1 * p2 * R1[i] + m22 * r2e
        fastest = max(fastest, abs(m11), abs(m22))
    return fastest


@njit(cache=True)
def face_directions(h, out):
    """+1 where the face between cells k-1 and k carries grains towards -x, -1 towards +x.

    ``out`` has n+1 entries (faces); the two exterior faces get 0 (closed).
    """
    n = h.shape[0]
    out[0] = 0.0
    out[n] = 0.0
    for k in range(1, n):
        out[k] = 1.0 if h[k] >= h[k - 1] else -1.0
    return out


@njit(cache=True)
def update_surface(h, R1, R2, G1, G2, dt, dx, v, J1, J2, work):
    """One explicit step of eqs. dot_R and dot_h, in place.

    ``G1, G2`` are the exchange rates actually carried out (after the deposit
    has settled what can be laid or picked up).  ``work`` is scratch of size
    ``2 (n + 1)``.  Convection uses the old h and R.
    """
    n = h.shape[0]
    F1 = work[: n + 1]
    F2 = work[n + 1: 2 * (n + 1)]
    # flux through face k, positive towards -x
    F1[0] = 0.0
    F2[0] = 0.0
    F1[n] = 0.0
    F2[n] = 0.0
    for k in range(1, n):
        if h[k] >= h[k - 1]:
            F1[k] = v * R1[k]
            F2[k] = v * R2[k]
        else:
            F1[k] = -v * R1[k - 1]
            F2[k] = -v * R2[k - 1]
    c = dt / dx
    for i in range(n):
        R1[i] += c * (F1[i + 1] - F1[i]) + dt * G1[i]
        R2[i] += c * (F2[i + 1] - F2[i]) + dt * G2[i]
        h[i] -= dt * (G1[i] + G2[i])
    R1[n - 1] += c * J1
    R2[n - 1] += c * J2


@njit(cache=True)
def stable_dt(R1, R2, dx, v, gamma, cfl, gamma_dt, fastest=0.0):
    """Largest step allowed: convection CFL, exchange rates, uphill motion of h.

    ``rate dt <= gamma_dt`` with rate the larger of gamma and the fastest
    diagonal exchange rate ``fastest`` (from :func:`exchange_rates`); the
    exchange moves the surface uphill at speed ``gamma R`` (docs/model.md, section 6.4), so
    ``gamma max(R) dt / dx <= cfl`` as well.
    """
    rmax = 0.0
    for i in range(R1.shape[0]):
        r = R1[i] + R2[i]
        if r > rmax:
            rmax = r
    dt = min(cfl * dx / v, gamma_dt / max(gamma, fastest))
    if rmax > 0.0:
        dt = min(dt, cfl * dx / (gamma * rmax))
    return dt


@njit(cache=True)
def land_on(t, dt, t_end):
    """The step to take from t: ``dt``, or what lands exactly on ``t_end``.

    Within 1.5 steps of ``t_end`` the remainder is split in two rather than
    leaving a sliver of a step.
    """
    if t + dt >= t_end:
        return t_end - t
    if t + 1.5 * dt > t_end:
        return 0.5 * (t_end - t)
    return dt
