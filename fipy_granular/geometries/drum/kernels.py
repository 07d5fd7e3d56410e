"""Compiled (numba) pieces of the rotating drum (:class:`fipy_granular.geometries.drum.model.Drum`).

The drum's step, all of it compiled: exchange of the rolling layer with the
surface store, convection of the rolling layer downhill, advection of the store
along the chord by the rigid rotation, and the passage of the co-rotating bed
through the chord (a bed cell leaving the bed on the rising side gives its
grains to the store; one entering on the falling side is filled from it).  The
geometry and the reasons are in the module docstring of
:mod:`fipy_granular.geometries.drum.model`.  The exchange rates and the step control are the
silo's (:func:`~fipy_granular.numerics.kernel.exchange_rates`,
:func:`~fipy_granular.numerics.stepping.stable_dt`,
:func:`~fipy_granular.numerics.stepping.land_on`).
"""

import math

import numpy as np
from ..._jit import njit
from ...numerics.kernel import exchange_rates
from ...numerics.stepping import BROKEN, OK, PAUSED, drum_limit, land_on, stable_dt

__all__ = ["drum_advance", "arc_inside"]

_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _overlap(a0, a1, b0, b1):
    lo = a0 if a0 > b0 else b0
    hi = a1 if a1 < b1 else b1
    return hi - lo if hi > lo else 0.0


@njit(cache=True)
def arc_inside(b, width, rot, a0):
    """Length of the co-rotating arc ``[b, b + width)`` inside the bed at rotation ``rot``.

    The bed occupies the angles ``(-a0, a0)`` (measured counter-clockwise
    from the foot of the perpendicular from the axis onto the chord); the arc
    sits at ``[b + rot, b + rot + width)``.
    """
    if a0 <= 0.0:
        return 0.0
    if a0 >= math.pi:
        return width
    u = (b + rot + a0) % _TWO_PI
    return (_overlap(u, u + width, 0.0, 2.0 * a0)
            + _overlap(u, u + width, _TWO_PI, _TWO_PI + 2.0 * a0))


@njit(cache=True, inline="always")
def _fill_falling(vol1, vol2, sub1, sub2, lay1, lay2, R1, R2, dn_ptr, dn_col, dn_w, i, j,
                  target, ds):
    """Bed cell ``(i, j)`` entering on the falling side gets ``target`` of volume from the
    store's columns ``dn_col[dn_ptr[i]:dn_ptr[i + 1]]`` by the weights ``dn_w`` (each column's
    store, then its layer, then its rolling grains: :func:`_take`)."""
    for p in range(dn_ptr[i], dn_ptr[i + 1]):
        k = dn_col[p]
        y1, y2 = _take(k, target * dn_w[p], sub1, sub2, lay1, lay2, R1, R2, ds)
        vol1[i, j] += y1
        vol2[i, j] += y2


@njit(cache=True, inline="always")
def _slides(h, af, slide, beta, ds, R1, R2, lay1, lay2, sub1, sub2, layer_volume):
    """The slides: a column steeper than ``slide`` over its lower neighbour sets half its
    excess (over the chord's ``beta``) rolling, settled out of the store (what the
    exchange's rates cannot erode fast enough; docs/model.md, section 5.3)."""
    n = R1.shape[0]
    rise = math.tan(slide - beta) * ds
    for k in range(1, n):
        if af[k] > slide:
            excess = 0.5 * (h[k] - h[k - 1] - rise) * ds
            if excess > 0.0:
                o1, o2 = _settle(k, excess, 0.0, lay1, lay2, sub1, sub2, layer_volume)
                R1[k] += o1 / ds
                R2[k] += o2 / ds


@njit(cache=True, inline="always")
def _give_rising(vol1, vol2, sub1, sub2, up_ptr, up_col, up_w, i, j, fr):
    """The share ``fr`` of bed cell ``(i, j)`` leaving on the rising side, given to the bottom
    of the store's columns ``up_col[up_ptr[i]:up_ptr[i + 1]]`` by the weights ``up_w`` (the
    last column takes the remainder: nothing is lost to round-off)."""
    x1 = vol1[i, j] * fr
    x2 = vol2[i, j] * fr
    vol1[i, j] = vol1[i, j] - x1 if fr < 1.0 else 0.0
    vol2[i, j] = vol2[i, j] - x2 if fr < 1.0 else 0.0
    p0 = up_ptr[i]
    p1 = up_ptr[i + 1]
    r1 = x1
    r2 = x2
    for p in range(p0, p1):
        k = up_col[p]
        if p == p1 - 1:
            y1 = r1
            y2 = r2
        else:
            y1 = x1 * up_w[p]
            y2 = x2 * up_w[p]
        r1 -= y1
        r2 -= y2
        sub1[k] += y1
        sub2[k] += y2


@njit(cache=True)
def _sweep_overlap(lo, length, j, dphi):
    """Length of the angular interval ``[lo, lo + length)`` (mod 2 pi) inside cell j."""
    u = (lo - j * dphi) % _TWO_PI
    return _overlap(u, u + length, 0.0, dphi) + _overlap(u, u + length, _TWO_PI, _TWO_PI + dphi)


@njit(cache=True)
def _normalise(k, lay1, lay2, sub1, sub2, layer_volume):
    """Keep column k's surface layer at ``layer_volume``: overflow beneath, refill from beneath.

    The column is read once and written once, arithmetic on scalars between (as
    :func:`_take`: numba's reference counting in branches that write arrays cost more
    than the arithmetic)."""
    l1 = lay1[k]
    l2 = lay2[k]
    b1 = sub1[k]
    b2 = sub2[k]
    s = l1 + l2
    if s > layer_volume:
        fr = (s - layer_volume) / s
        e1 = l1 * fr
        e2 = l2 * fr
        l1 -= e1
        l2 -= e2
        b1 += e1
        b2 += e2
    elif s < layer_volume:
        b = b1 + b2
        if b > 0.0:
            need = layer_volume - s
            if need >= b:
                l1 += b1
                l2 += b2
                b1 = 0.0
                b2 = 0.0
            else:
                fr = need / b
                e1 = b1 * fr
                e2 = b2 * fr
                b1 -= e1
                b2 -= e2
                l1 += e1
                l2 += e2
    lay1[k] = l1
    lay2[k] = l2
    sub1[k] = b1
    sub2[k] = b2


@njit(cache=True, inline="always")
def _part(need, a, b):
    """``(x1, x2, rest1, rest2)``: up to ``need`` of the pair ``(a, b)``, in proportion."""
    tot = a + b
    if need <= 0.0 or tot <= 0.0:
        return 0.0, 0.0, a, b
    if need < tot:
        fr = need / tot
        x1 = a * fr
        x2 = b * fr
        return x1, x2, a - x1, b - x2
    return a, b, 0.0, 0.0


@njit(cache=True)
def _take(k, need, sub1, sub2, lay1, lay2, R1, R2, ds):
    """Take up to ``need`` from column k: the store beneath, the layer, then the rolling grains.

    Returns the volumes of species 1 and 2 taken.  The arrays are read once and written
    once (:func:`_part` on scalars between): the same numbers as taking source by source,
    without numba's reference counting in the branches (which cost 100 ns a call).
    """
    r1 = R1[k]
    r2 = R2[k]
    x1, x2, s1, s2 = _part(need, sub1[k], sub2[k])
    need = need - (x1 + x2)
    y1, y2, l1, l2 = _part(need, lay1[k], lay2[k])
    need = need - (y1 + y2)
    a = r1 * ds
    b = r2 * ds
    z1, z2, c1, c2 = _part(need, a, b)
    took = need > 0.0 and a + b > 0.0
    sub1[k] = s1
    sub2[k] = s2
    lay1[k] = l1
    lay2[k] = l2
    R1[k] = c1 / ds if took else r1
    R2[k] = c2 / ds if took else r2
    return x1 + y1 + z1, x2 + y2 + z2


@njit(cache=True, inline="always")
def _settle_values(q1, q2, a1, a2, b1, b2):
    """:func:`_settle` on scalars: ``(o1, o2, a1, a2, b1, b2)``, the volumes set rolling
    (< 0: laid) and the layer ``a`` and the store ``b`` after."""
    q = q1 + q2
    r1 = 0.0
    r2 = 0.0
    if q <= 0.0:
        tot = -q
        if tot > 0.0:
            c1 = min(max(-q1 / tot, 0.0), 1.0)
            l1 = c1 * tot
            l2 = tot - l1
            a1 = a1 + l1
            a2 = a2 + l2
            r1 = -l1
            r2 = -l2
    else:
        q = min(q, a1 + a2 + b1 + b2)
        s = a1 + a2
        if s > 0.0:
            tl = min(q, s)
            fr = tl / s
            x1 = a1 * fr
            x2 = a2 * fr
            a1 = a1 - x1 if fr < 1.0 else 0.0
            a2 = a2 - x2 if fr < 1.0 else 0.0
            r1 += x1
            r2 += x2
            q -= tl
        b = b1 + b2
        if q > 0.0 and b > 0.0:
            fr = min(q / b, 1.0)
            x1 = b1 * fr
            x2 = b2 * fr
            b1 = b1 - x1 if fr < 1.0 else 0.0
            b2 = b2 - x2 if fr < 1.0 else 0.0
            r1 += x1
            r2 += x2
    return r1, r2, a1, a2, b1, b2


@njit(cache=True)
def _settle(k, q1, q2, lay1, lay2, sub1, sub2, layer_volume):
    """Settle the proposed exchange of column k with its store (the silo's rules).

    ``q_a`` > 0: static grains set rolling; < 0: rolling grains captured.
    Accretion lays the composition ``-q_a / q`` cut into [0, 1]; erosion
    picks up the layer's composition, then the store's beneath; the chord is
    a floor that is never eroded.  Returns the volumes set rolling (< 0: laid).  The
    column is read once and written once (:func:`_settle_values`, as :func:`_take`).
    """
    o1, o2, a1, a2, b1, b2 = _settle_values(q1, q2, lay1[k], lay2[k], sub1[k], sub2[k])
    lay1[k] = a1
    lay2[k] = a2
    sub1[k] = b1
    sub2[k] = b2
    return o1, o2


@njit(cache=True)
def drum_advance(vol1, vol2, sub1, sub2, lay1, lay2, R1, R2,
                 a0, area, up_ptr, up_col, up_w, dn_ptr, dn_col, dn_w,
                 table, theta_max, lam, ds, v, gamma, omega, e, beta, slide, advect, cfl, gamma_dt,
                 layer_volume, t, t_end, max_steps):
    """Step the drum from ``t`` to ``t_end`` (or ``max_steps`` steps), in place.

    Returns ``(t, steps, status, where)`` with status OK, PAUSED or BROKEN
    (``where``: the broken surface cell).
    """
    n = R1.shape[0]
    n_rho, n_phi = vol1.shape
    dphi = _TWO_PI / n_phi
    h = np.empty(n)
    af = np.empty(n + 1)
    theta = np.empty(n)
    phi1 = np.empty(n)
    G1 = np.empty(n)
    G2 = np.empty(n)
    F1 = np.empty(n + 1)
    F2 = np.empty(n + 1)
    Q1 = np.empty(n + 1)
    Q2 = np.empty(n + 1)
    steps = 0
    while t < t_end and steps < max_steps:
        # ---- angle (Rouy-Tourin upwinded on the chord), composition, rates
        hmax = 0.0
        for k in range(n):
            h[k] = (sub1[k] + sub2[k] + lay1[k] + lay2[k]) / ds
            hmax = max(hmax, h[k])
        af[0] = beta
        af[n] = beta
        for k in range(1, n):
            af[k] = beta + math.atan((h[k] - h[k - 1]) / ds)
        for k in range(n):
            theta[k] = max(af[k], -af[k + 1], 0.0)
            s = lay1[k] + lay2[k]
            if s > 0.0:
                phi1[k] = lay1[k] / s
            else:
                r = R1[k] + R2[k]
                phi1[k] = R1[k] / r if r > 0.0 else 0.5
        fastest = exchange_rates(theta, phi1, R1, R2, table, theta_max, lam, G1, G2)
        dt = drum_limit(stable_dt(R1, R2, ds, v, gamma, cfl, gamma_dt, fastest), ds, cfl,
                        dphi, omega, advect, e, hmax)
        dt = land_on(t, dt, t_end)
        t_new = t_end if t + dt >= t_end else t + dt
        # ---- rolling fluxes through the faces (old R), positive towards -s
        for k in range(1, n):
            if af[k] >= 0.0:
                F1[k] = v * R1[k]
                F2[k] = v * R2[k]
            else:
                F1[k] = -v * R1[k - 1]
                F2[k] = -v * R2[k - 1]
        F1[n] = 0.0
        F2[n] = 0.0
        F1[0] = v * R1[0]  # the lower end: grains stop there (captured below)
        F2[0] = v * R2[0]
        # ---- store carried along the chord: flux Omega (e h - h^2/2), upwind
        Q1[0] = 0.0
        Q2[0] = 0.0
        Q1[n] = 0.0
        Q2[n] = 0.0
        for k in range(1, n):
            u = e - 0.5 * h[k - 1]
            j = k - 1
            if u < 0.0:
                u = e - 0.5 * h[k]
                j = k
                if u >= 0.0:
                    u = 0.0
            elif e - 0.5 * h[k] < 0.0:
                u = 0.0  # diverging face: nothing crosses
            tot = sub1[j] + sub2[j] + lay1[j] + lay2[j]
            if u == 0.0 or tot <= 0.0 or not advect:
                Q1[k] = 0.0
                Q2[k] = 0.0
                continue
            vol = abs(dt * omega * u * h[j])  # towards +s when u > 0
            fr = min(vol / tot, 1.0)
            # carried at the column's mean composition (store and layer alike)
            sgn = 1.0 if u > 0.0 else -1.0
            Q1[k] = sgn * fr * (sub1[j] + lay1[j])
            Q2[k] = sgn * fr * (sub2[j] + lay2[j])
        # ---- exchange settled with the store, then the rolling update
        c = dt / ds
        for k in range(n):
            o1, o2 = _settle(k, G1[k] * dt * ds, G2[k] * dt * ds, lay1, lay2, sub1, sub2,
                             layer_volume)
            R1[k] += c * (F1[k + 1] - F1[k]) + o1 / ds
            R2[k] += c * (F2[k + 1] - F2[k]) + o2 / ds
        lay1[0] += dt * F1[0]
        lay2[0] += dt * F2[0]
        # ---- slides: a column steeper than ``slide`` over its lower neighbour sets
        # half its excess rolling (what the exchange's rates cannot erode fast enough)
        _slides(h, af, slide, beta, ds, R1, R2, lay1, lay2, sub1, sub2, layer_volume)
        # ---- store advection: out of the donor proportionally, into the layer and store
        for k in range(1, n):
            if Q1[k] == 0.0 and Q2[k] == 0.0:
                continue
            j = k - 1 if Q1[k] + Q2[k] > 0.0 else k
            dst = k if j == k - 1 else k - 1
            x1 = abs(Q1[k])
            x2 = abs(Q2[k])
            t1, t2 = _take_store(j, x1, x2, sub1, sub2, lay1, lay2)
            sub1[dst] += t1
            sub2[dst] += t2
        # ---- the bed crosses the chord
        rot0 = omega * t
        rot1 = omega * t_new
        sweep = rot1 - rot0
        for i in range(n_rho):
            if not (0.0 < a0[i] < math.pi):
                continue
            A = area[i]
            # rising side: the material at co-rotating angles [a0 - rot1, a0 - rot0) leaves
            lo = (a0[i] - rot1) % _TWO_PI
            j0 = int(lo / dphi)
            for m in range(int((lo + sweep) / dphi) - j0 + 1):
                j = (j0 + m) % n_phi
                ov = _sweep_overlap(lo, sweep, j, dphi)
                if ov <= 0.0:
                    continue
                inside = arc_inside(j * dphi, dphi, rot0, a0[i])
                fr = ov / inside if inside > ov else 1.0
                _give_rising(vol1, vol2, sub1, sub2, up_ptr, up_col, up_w, i, j, fr)
            # falling side: the material at [-a0 - rot1, -a0 - rot0) enters, filled from the store
            lo = (-a0[i] - rot1) % _TWO_PI
            j0 = int(lo / dphi)
            for m in range(int((lo + sweep) / dphi) - j0 + 1):
                j = (j0 + m) % n_phi
                ov = _sweep_overlap(lo, sweep, j, dphi)
                if ov <= 0.0:
                    continue
                target = min(A * ov / dphi, A - vol1[i, j] - vol2[i, j])
                if target <= 0.0:
                    continue
                _fill_falling(vol1, vol2, sub1, sub2, lay1, lay2, R1, R2, dn_ptr, dn_col, dn_w,
                              i, j, target, ds)
        for k in range(n):
            _normalise(k, lay1, lay2, sub1, sub2, layer_volume)
        t = t_new
        steps += 1
        for k in range(n):
            if not (math.isfinite(R1[k]) and math.isfinite(R2[k]) and R1[k] >= -1e-12
                    and R2[k] >= -1e-12 and math.isfinite(sub1[k] + sub2[k] + lay1[k]
                                                          + lay2[k])):
                return t, steps, BROKEN, k
    return t, steps, (OK if t >= t_end else PAUSED), -1


@njit(cache=True)
def _take_store(j, x1, x2, sub1, sub2, lay1, lay2):
    """Take ``x1, x2`` from column j's store and layer in proportion to what each holds."""
    a1 = sub1[j] + lay1[j]
    a2 = sub2[j] + lay2[j]
    t1 = min(x1, a1)
    t2 = min(x2, a2)
    if a1 > 0.0:
        f = t1 / a1
        if f >= 1.0:
            sub1[j] = 0.0
            lay1[j] = 0.0
        else:
            sub1[j] -= sub1[j] * f
            lay1[j] -= lay1[j] * f
    if a2 > 0.0:
        f = t2 / a2
        if f >= 1.0:
            sub2[j] = 0.0
            lay2[j] = 0.0
        else:
            sub2[j] -= sub2[j] * f
            lay2[j] -= lay2[j] * f
    return t1, t2
