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

Two time integrations of the exchange use this discretisation (the update,
:func:`update_surface`, is the same): the explicit rates of
:func:`exchange_rates` with the step of :func:`.stepping.stable_dt` (``stepping =
"reference"``), and the exact integration over a step of the linear
exchange with theta, phi and e frozen (:func:`exact_exchange`, exponential
Euler) with the step of :func:`.stepping.fast_dt` (``stepping = "fast"``).
The step rules live in :mod:`.stepping`.
"""

import math

from .._jit import njit
from .stepping import flow_speeds, slab_fast_limit

__all__ = ["downhill_angle", "angle_and_fast_limit", "exchange_rates", "face_directions", "update_surface",
           "phi_functions", "exponential_step", "exact_exchange", "exact_change",
           "flow_fluxes", "update_surface_flow", "exchange_rates_flow", "exact_exchange_flow",
           "exact_change_flow"]


@njit(cache=True, inline="always")
def _screening_exponent(lam, r1, r):
    """``-lambda R_1 / R``, the exponent of the screening, kept in [-lambda, 0].

    R_a may hold round-off below zero (a step accepts R >= -1e-12); in a cell
    that has almost drained (subnormal R, the toe of a heap) such a round-off
    makes R_1 / R anything (-80 was met: exp(+960) is infinite), so the
    exponent is cut to its range.  The same bits as ``-lam * r1 / r`` for
    every cell whose R_1, R_2 >= 0.
    """
    x = -lam * r1 / r
    return 0.0 if x > 0.0 else (-lam if x < -lam else x)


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
def angle_and_fast_limit(h, R1, R2, dx, v, gamma, cfl, cfl_uphill, small_angle, out):
    """:func:`downhill_angle` into ``out`` and :func:`.stepping.fast_dt`'s limit, same bits, one
    pass: a face's slope divided once (times ``1 / dx`` for dx a power of two: the same number),
    no ``atan(0)``, no ``R / (1 + tan^2)`` where R is below the fastest met."""
    n = h.shape[0]
    pow2, inv = math.frexp(dx)[0] == 0.5, 1.0 / dx
    speed, nout, sr = 0.0, 1, 0.0  # sr: the slope of the face right of cell i (0 at the end)
    for i in range(n - 1, -1, -1):
        d = h[i] - h[i - 1] if i > 0 else 0.0
        sl = 0.0 if i == 0 else (d * inv if pow2 else d / dx)
        t = max(sl, -sr, 0.0)
        out[i] = t if (small_angle or t == 0.0) else math.atan(t)
        r = R1[i] + R2[i]
        if not r <= 0.0:  # as fast_dt: cells holding grains (a NaN too)
            if i > 0 and i < n - 1 and sl >= 0.0 and sr < 0.0:
                nout = 2
            if not r <= speed:  # r / (1 + t t) <= r: below the fastest, it cannot raise it
                c = r if small_angle else r / (1.0 + t * t)
                speed = c if c > speed else speed
        sr = sl
    return slab_fast_limit(dx, v, gamma, cfl, cfl_uphill, nout, speed)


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
        e = math.exp(_screening_exponent(lam, R1[i], r)) if (lam > 0.0 and r > 0.0) else 1.0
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


# --------------------------------------------------------------------------
# "fast" stepping: the exchange integrated exactly over a step
# --------------------------------------------------------------------------

_KEEP = 1e-3  # exact_exchange: fraction of the convected content never captured in a step


@njit(cache=True)
def phi_functions(z):
    """``phi_1(z) = (e^z - 1) / z`` and ``phi_2(z) = (e^z - 1 - z) / z^2``, to round-off.

    Series below ``|z| = 0.01`` (truncation below 1e-16), ``expm1``
    otherwise (relative cancellation in ``phi_2`` below 1e-13).
    """
    if abs(z) < 1e-2:
        p1 = 1.0 + z * (0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0
                                                                       + z / 720.0))))
        p2 = 0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0 + z * (1.0 / 720.0
                                                                              + z / 5040.0))))
        return p1, p2
    em = math.expm1(z)
    return em / z, (em - z) / (z * z)


@njit(cache=True, inline="always")
def _phi1(z):
    """``phi_1`` alone (as :func:`phi_functions`, one division fewer)."""
    if abs(z) < 1e-2:
        return 1.0 + z * (0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0
                                                                        + z / 720.0))))
    return math.expm1(z) / z


@njit(cache=True)
def exponential_step(a11, a12, a21, a22, y1, y2, dt):
    """``dt phi_1(A dt) y`` for a 2x2 matrix A with ``a12 a21 >= 0`` (real eigenvalues).

    The exact change over ``dt`` of ``dR/dt = A R + S`` from ``R_0`` is this
    with ``y = A R_0 + S`` (exponential Euler, exact for constant A and S).
    ``f(Z) = f(l_2) I + f[l_1, l_2] (Z - l_2 I)`` with the eigenvalues
    ``l_1 >= l_2`` of ``Z = A dt`` and the divided difference ``f[l_1, l_2]``
    (``f'`` at the mean when they are within 1e-5: error below 1e-10).
    """
    z11 = a11 * dt
    z12 = a12 * dt
    z21 = a21 * dt
    z22 = a22 * dt
    half = 0.5 * (z11 - z22)
    root = math.sqrt(half * half + max(z12 * z21, 0.0))
    mean = 0.5 * (z11 + z22)
    l1 = mean + root
    l2 = mean - root
    f2 = _phi1(l2)
    if 2.0 * root > 1e-5:
        dd = (_phi1(l1) - f2) / (l1 - l2)
    else:
        p1, p2 = phi_functions(mean)
        dd = p1 - p2  # phi_1' = phi_1 - phi_2
    zy1 = z11 * y1 + z12 * y2 - l2 * y1
    zy2 = z21 * y1 + z22 * y2 - l2 * y2
    return dt * (f2 * y1 + dd * zy1), dt * (f2 * y2 + dd * zy2)


@njit(cache=True)
def exact_exchange(h, theta, phi1, R1, R2, table, theta_max, lam, dt, dx, v, J1, J2, q1, q2):
    """Volumes ``q_a`` exchanged over a step (static to rolling), exact for the frozen flow.

    Over the step, theta, phi and the percolation screening ``e = exp(-lambda
    R_1/R)`` are frozen (at their values at the start), so that ``Gamma =
    A R`` is linear in R (eq. canonical, ``A = M`` with its second column
    times e), and the convection of eq. dot_R is the constant source S of
    the upwind fluxes of :func:`update_surface` (old h and R, influx at the
    pour cell).  ``dR/dt = A R + S`` is then integrated exactly
    (:func:`exponential_step`); ``q_a = (R_a(dt) - R_a(0) - dt S_a) dx`` is
    the exchanged volume, cut so that no species is captured beyond
    ``1 - 1e-3`` of what the cell holds after convection (``R_a(dt) > 0``,
    against round-off; only the toe of a heap, where the rolling layer
    drains completely, meets the cut).  Conservation is exact whatever the
    cut: the surface flow applies the volumes the deposit settles
    (docs/model.md, section 6.7).  At a steady state (``A R + S = 0``)
    nothing changes: the scheme has the steady states of the explicit one
    (docs/model.md, section 6.5, and section 4 for the steady filling).
    Theta is the upwinded downhill angle of docs/model.md, section 6.4.
    Returns nothing; fills q1, q2.
    """
    n = theta.shape[0]
    m = table.shape[1]
    step = theta_max / (m - 1)
    inv_dx = 1.0 / dx
    for i in range(n):
        # convection source (as update_surface): faces i (left) and i+1 (right)
        s1 = 0.0
        s2 = 0.0
        if i > 0:  # face i, flux towards -x leaves cell i, towards +x enters it
            if h[i] >= h[i - 1]:
                s1 -= v * R1[i]
                s2 -= v * R2[i]
            else:
                s1 += v * R1[i - 1]
                s2 += v * R2[i - 1]
        if i < n - 1:  # face i+1
            if h[i + 1] >= h[i]:
                s1 += v * R1[i + 1]
                s2 += v * R2[i + 1]
            else:
                s1 -= v * R1[i]
                s2 -= v * R2[i]
        else:
            s1 += J1
            s2 += J2
        s1 *= inv_dx
        s2 *= inv_dx
        r1 = R1[i]
        r2 = R2[i]
        if r1 == 0.0 and r2 == 0.0 and s1 == 0.0 and s2 == 0.0:
            q1[i] = 0.0  # nothing rolls here or arrives: nothing to exchange
            q2[i] = 0.0
            continue
        dr1, dr2 = exact_change(table, theta_max, step, theta[i], phi1[i], r1, r2, s1, s2, lam,
                                dt)
        q1[i] = (dr1 - dt * s1) * dx
        q2[i] = (dr2 - dt * s2) * dx


@njit(cache=True)
def exact_change(table, theta_max, step, theta, p1, r1, r2, s1, s2, lam, dt):
    """The change of ``(R_1, R_2)`` of one cell over a step, exchange integrated exactly.

    ``dR/dt = A R + S`` with ``A`` the matrix of eq. canonical (its second
    column times the screening ``e = exp(-lambda R_1/R)``) at the frozen
    ``theta`` and ``phi_1 = p1``, and ``S = (s1, s2)`` the convection source;
    :func:`exponential_step`.  ``table`` holds the six collision functions on
    steps ``step`` of theta (linear interpolation).  The capture is cut at
    ``1 - 1e-3`` of what convection leaves (see :func:`exact_exchange`).
    Shared by the 2-D cell and the cylinder's rings.
    """
    m = table.shape[1]
    pos = min(max(theta, 0.0), theta_max) / step
    k = min(int(pos), m - 2)
    w = pos - k
    d1 = table[0, k] * (1.0 - w) + table[0, k + 1] * w
    x1 = table[1, k] * (1.0 - w) + table[1, k + 1] * w
    z1 = table[2, k] * (1.0 - w) + table[2, k + 1] * w
    d2 = table[3, k] * (1.0 - w) + table[3, k + 1] * w
    x2 = table[4, k] * (1.0 - w) + table[4, k + 1] * w
    z2 = table[5, k] * (1.0 - w) + table[5, k + 1] * w
    p2 = 1.0 - p1
    r = r1 + r2
    e = math.exp(_screening_exponent(lam, r1, r)) if (lam > 0.0 and r > 0.0) else 1.0
    a11 = d1 * p1 - z1 * p2
    a12 = x2 * p1 * e
    a21 = x1 * p2
    a22 = (d2 * p2 - z2 * p1) * e
    dr1, dr2 = exponential_step(a11, a12, a21, a22, a11 * r1 + a12 * r2 + s1,
                                a21 * r1 + a22 * r2 + s2, dt)
    # capture at most (1 - 1e-3) of what convection leaves (r + dt s >= 1e-6 r by
    # stepping.fast_dt): the remainder, >= 1e-9 of the terms of the update, outweighs its
    # round-off, so R stays >= 0 exactly (checkpoints require it)
    dr1 = max(dr1, -r1 + _KEEP * (r1 + dt * s1))
    dr2 = max(dr2, -r2 + _KEEP * (r2 + dt * s2))
    return dr1, dr2


# --------------------------------------------------------------------------
# flow laws (docs/model.md, section 6.10): thick flows, exchange depth, stopping.
# The paper's law (thin, no cap, no stopping) never comes here: its functions above are
# kept bit for bit.
# --------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _cap_and_stop(r, theta, depth, stop, gamma):
    """``(c, k)``: the exchange's share ``min(R, l) / R`` of a layer r (BRdG's sublayer of
    thickness l = ``depth``; 1 for an empty cell or ``depth = inf``) and the stopping rate
    ``k = gamma (stop - theta)`` below the stopping angle (radians; 0 above it)."""
    c = depth / r if r > depth else 1.0
    k = gamma * (stop - theta) if theta < stop else 0.0
    return c, k


@njit(cache=True)
def flow_fluxes(h, R1, R2, v, thick, shear, F1, F2):
    """Face fluxes of each species (positive towards -x), upwinded by the slope as in
    :func:`update_surface`: ``mean(R) R_a`` of the upper cell with the mean speed of
    :func:`.stepping.flow_speeds` (v: the thin law; ``shear R / 2``: the thick law, total
    flux ``shear R^2 / 2``).  F has n+1 entries, the end faces closed."""
    n = h.shape[0]
    F1[0] = 0.0
    F2[0] = 0.0
    F1[n] = 0.0
    F2[n] = 0.0
    for k in range(1, n):
        j = k if h[k] >= h[k - 1] else k - 1
        u = flow_speeds(thick, v, shear, R1[j] + R2[j])[0]
        sign = 1.0 if j == k else -1.0
        F1[k] = sign * u * R1[j]
        F2[k] = sign * u * R2[j]


@njit(cache=True)
def update_surface_flow(h, R1, R2, G1, G2, dt, dx, v, J1, J2, thick, shear, work):
    """:func:`update_surface` with the fluxes of :func:`flow_fluxes` (a flow law's speed).

    The settled exchange ``G_a`` and the influx as there: each species is conserved to
    round-off whatever the law (docs/model.md, section 6.7).
    """
    n = h.shape[0]
    F1 = work[: n + 1]
    F2 = work[n + 1: 2 * (n + 1)]
    flow_fluxes(h, R1, R2, v, thick, shear, F1, F2)
    c = dt / dx
    for i in range(n):
        R1[i] += c * (F1[i + 1] - F1[i]) + dt * G1[i]
        R2[i] += c * (F2[i + 1] - F2[i]) + dt * G2[i]
        h[i] -= dt * (G1[i] + G2[i])
    R1[n - 1] += c * J1
    R2[n - 1] += c * J2


@njit(cache=True)
def exchange_rates_flow(theta, phi1, R1, R2, table, theta_max, lam, depth, stop, gamma,
                        G1, G2, P1=None, stops=None):
    """:func:`exchange_rates` of a flow law: ``Gamma = c M (R_1, R_2 e) - k (R_1, R_2)``.

    ``c = min(R, l) / R`` (only the sublayer l exchanges, BRdG) and ``k`` the stopping
    rate (:func:`_cap_and_stop`; each species stops at its own share).  Returns the
    largest diagonal rate ``c |M_aa| + k`` (the reference stepping's step).  ``P1``: the
    percolated small grains of finite-rate percolation, ``e = exp(-lambda P_1 / R)``
    (None: ``P_1 = R_1``, the paper's); ``stops``: each cell's stopping angle
    (hysteresis, :func:`.flow_state.hysteresis_stops`; None: ``stop`` everywhere);
    docs/model.md, sections 6.10.1 and 6.10.2.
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
        sc = R1[i] if P1 is None else P1[i]
        e = math.exp(_screening_exponent(lam, sc, r)) if (lam > 0.0 and r > 0.0) else 1.0
        c, ks = _cap_and_stop(r, theta[i], depth, stop if stops is None else stops[i], gamma)
        r2e = R2[i] * e
        m11 = d1 * p1 - z1 * p2
        m22 = d2 * p2 - z2 * p1
        G1[i] = c * (m11 * R1[i] + x2 * p1 * r2e) - ks * R1[i]
        G2[i] = c * (x1 * p2 * R1[i] + m22 * r2e) - ks * R2[i]
        fastest = max(fastest, c * abs(m11) + ks, c * abs(m22) + ks)
    return fastest


@njit(cache=True)
def exact_exchange_flow(h, theta, phi1, R1, R2, table, theta_max, lam, dt, dx, v, J1, J2,
                        thick, shear, depth, stop, gamma, work, q1, q2, P1=None, stops=None):
    """:func:`exact_exchange` of a flow law: the source S from :func:`flow_fluxes`, the
    exchange of :func:`exact_change_flow` (cap and stopping frozen over the step with
    theta, phi and e).  ``work`` is scratch of size ``2 (n + 1)``; ``P1`` and ``stops`` as
    in :func:`exchange_rates_flow` (frozen over the step)."""
    n = theta.shape[0]
    m = table.shape[1]
    step = theta_max / (m - 1)
    F1 = work[: n + 1]
    F2 = work[n + 1: 2 * (n + 1)]
    flow_fluxes(h, R1, R2, v, thick, shear, F1, F2)
    inv_dx = 1.0 / dx
    for i in range(n):
        s1 = F1[i + 1] - F1[i]
        s2 = F2[i + 1] - F2[i]
        if i == n - 1:
            s1 += J1
            s2 += J2
        s1 *= inv_dx
        s2 *= inv_dx
        r1 = R1[i]
        r2 = R2[i]
        if r1 == 0.0 and r2 == 0.0 and s1 == 0.0 and s2 == 0.0:
            q1[i] = 0.0
            q2[i] = 0.0
            continue
        dr1, dr2 = exact_change_flow(table, theta_max, step, theta[i], phi1[i], r1, r2, s1, s2,
                                     lam, dt, depth, stop if stops is None else stops[i], gamma,
                                     -1.0 if P1 is None else P1[i])
        q1[i] = (dr1 - dt * s1) * dx
        q2[i] = (dr2 - dt * s2) * dx


@njit(cache=True)
def exact_change_flow(table, theta_max, step, theta, p1, r1, r2, s1, s2, lam, dt, depth, stop,
                      gamma, sc1=-1.0):
    """:func:`exact_change` with ``A = c A_paper - k I`` (:func:`_cap_and_stop` frozen).

    The off-diagonal product stays ``>= 0`` (``c > 0``, k only on the diagonal), so the
    eigenvalues of :func:`exponential_step` stay real; the capture cut is the same.
    ``sc1 >= 0``: the percolated small grains ``P_1`` that screen (``e = exp(-lambda
    P_1 / R)``, section 6.10.1); negative (the default): ``R_1``, the paper's.
    """
    m = table.shape[1]
    pos = min(max(theta, 0.0), theta_max) / step
    k = min(int(pos), m - 2)
    w = pos - k
    d1 = table[0, k] * (1.0 - w) + table[0, k + 1] * w
    x1 = table[1, k] * (1.0 - w) + table[1, k + 1] * w
    z1 = table[2, k] * (1.0 - w) + table[2, k + 1] * w
    d2 = table[3, k] * (1.0 - w) + table[3, k + 1] * w
    x2 = table[4, k] * (1.0 - w) + table[4, k + 1] * w
    z2 = table[5, k] * (1.0 - w) + table[5, k + 1] * w
    p2 = 1.0 - p1
    r = r1 + r2
    e = math.exp(_screening_exponent(lam, r1 if sc1 < 0.0 else sc1, r)) \
        if (lam > 0.0 and r > 0.0) else 1.0
    c, ks = _cap_and_stop(r, theta, depth, stop, gamma)
    a11 = c * (d1 * p1 - z1 * p2) - ks
    a12 = c * x2 * p1 * e
    a21 = c * x1 * p2
    a22 = c * (d2 * p2 - z2 * p1) * e - ks
    dr1, dr2 = exponential_step(a11, a12, a21, a22, a11 * r1 + a12 * r2 + s1,
                                a21 * r1 + a22 * r2 + s2, dt)
    dr1 = max(dr1, -r1 + _KEEP * (r1 + dt * s1))
    dr2 = max(dr2, -r2 + _KEEP * (r2 + dt * s2))
    return dr1, dr2
