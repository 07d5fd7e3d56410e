"""The drum's fast stepping (``Drum(stepping="fast")``; docs/model.md, section 5.3, "Fast
stepping").

:func:`drum_advance_fast` is the drum's step (:func:`~.kernels.drum_advance`, or
:func:`~.kernels_flow.drum_advance_flow` under a flow law) with the silo's fast stepping
(docs/model.md, section 6.9):

- the exchange of each surface cell is integrated exactly over the step with theta, phi,
  the screening (and a flow law's cap and stopping rate) frozen and the convection of the
  rolling layer a constant source (:func:`~fipy_granular.numerics.kernel.exact_change`,
  :func:`~fipy_granular.numerics.kernel.exact_change_flow`); the volumes it proposes are
  settled with the store by the same rules (``_settle``), so each species is conserved
  to round-off and a steady state of the reference stepping is one of this stepping;
- the step is :func:`~fipy_granular.numerics.stepping.drum_fast_dt` (the outflow and
  uphill limits, no limit from the exchange rates) with the drum's own limits
  (:func:`~fipy_granular.numerics.stepping.drum_limit`, at ``fast_cfl``);
- the bed crosses the chord by the reference step's rule (rising cells give their grains
  to the store, falling cells are filled from it), its angles reduced with ``floor``
  rather than ``%`` and each cell's part inside the bed read off the sweep itself
  (:func:`_cross_fast`): the same volumes to round-off, at a third of the cost.

Slides, the store's advection, the surface layer, finite-rate percolation and hysteresis
are those of the reference steps, with their helpers.
"""

import math

import numpy as np

from ..._jit import njit
from ...numerics.flow_state import hysteresis_stops, percolation_relax
from ...numerics.kernel import exact_change, exact_change_flow
from ...numerics.stepping import (BROKEN, OK, PAUSED, drum_fast_dt, drum_limit, flow_speeds,
                                  land_on)
from .kernels import _fill_falling, _give_rising, _normalise, _settle, _slides, _take_store
from .kernels_flow import _percolation_fluxes, _store_fluxes

__all__ = ["drum_advance_fast"]

_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


@njit(cache=True, inline="always")
def _overlap(a0, a1, b0, b1):
    lo = a0 if a0 > b0 else b0
    hi = a1 if a1 < b1 else b1
    return hi - lo if hi > lo else 0.0


@njit(cache=True, inline="always")
def _wrap(x):
    """``x`` reduced to [0, 2 pi)."""
    y = x - _TWO_PI * math.floor(x * _INV_TWO_PI)
    return y - _TWO_PI if y >= _TWO_PI else (0.0 if y < 0.0 else y)


@njit(cache=True)
def _cross_fast(vol1, vol2, sub1, sub2, lay1, lay2, R1, R2, a0, area, up_ptr, up_col, up_w,
                dn_ptr, dn_col, dn_w, ds, rot0, rot1):
    """The bed passes the chord between the rotations ``rot0`` and ``rot1``
    (:func:`~.kernels_flow._cross_chord`'s rule).

    On each side of ring i the co-rotating angles swept, ``[lo, lo + sweep)``, are cut by
    the sectors ``[m dphi - off, (m + 1) dphi - off)`` (relative to lo); on the rising
    side the part of a sector inside the bed at ``rot0`` is its overlap with ``(sweep - 2
    a0, sweep)`` (mod 2 pi), the arc below the chord in the same relative angles.
    """
    n_rho, n_phi = vol1.shape
    dphi = _TWO_PI / n_phi
    inv_dphi = n_phi / _TWO_PI
    sweep = rot1 - rot0
    for i in range(n_rho):
        a = a0[i]
        if not (0.0 < a < math.pi):
            continue
        A = area[i]
        # rising side: [a0 - rot1, a0 - rot0) leaves the bed for the store
        lo = _wrap(a - rot1)
        jj = int(lo * inv_dphi)
        off = lo - jj * dphi
        bed0 = sweep - 2.0 * a
        for m in range(int((off + sweep) * inv_dphi) + 1):
            cl = m * dphi - off
            ov = _overlap(cl, cl + dphi, 0.0, sweep)
            if ov <= 0.0:
                continue
            j = jj + m  # integers: no modulo (an integer division)
            while j >= n_phi:
                j -= n_phi
            inside = (_overlap(cl, cl + dphi, bed0, sweep)
                      + _overlap(cl, cl + dphi, bed0 + _TWO_PI, sweep + _TWO_PI))
            fr = ov / inside if inside > ov else 1.0
            _give_rising(vol1, vol2, sub1, sub2, up_ptr, up_col, up_w, i, j, fr)
        # falling side: [-a0 - rot1, -a0 - rot0) enters, filled from the store
        lo = _wrap(-a - rot1)
        jj = int(lo * inv_dphi)
        off = lo - jj * dphi
        for m in range(int((off + sweep) * inv_dphi) + 1):
            cl = m * dphi - off
            ov = _overlap(cl, cl + dphi, 0.0, sweep)
            if ov <= 0.0:
                continue
            j = jj + m  # integers: no modulo (an integer division)
            while j >= n_phi:
                j -= n_phi
            target = min(A * ov * inv_dphi, A - vol1[i, j] - vol2[i, j])
            if target <= 0.0:
                continue
            _fill_falling(vol1, vol2, sub1, sub2, lay1, lay2, R1, R2, dn_ptr, dn_col, dn_w,
                          i, j, target, ds)


@njit(cache=True)
def drum_advance_fast(vol1, vol2, sub1, sub2, lay1, lay2, R1, R2,
                      a0, area, up_ptr, up_col, up_w, dn_ptr, dn_col, dn_w,
                      table, theta_max, lam, ds, v, gamma, omega, e, beta, slide, advect, cfl,
                      cfl_uphill, layer_volume, t, t_end, max_steps, law, thick, shear, depth,
                      stop, floor_speed, speed, start, P1, flowing):
    """Step the drum from ``t`` to ``t_end`` (or ``max_steps`` steps) with the fast stepping.

    ``cfl`` and ``cfl_uphill`` are ``fast_cfl`` and ``fast_uphill``; ``law`` False: the
    paper's law (``thick`` ... ``start`` not read); True: the flow law of
    :func:`~.kernels_flow.drum_advance_flow` (its arguments, ``P1`` and ``flowing``
    updated in place).  Returns ``(t, steps, status, where)`` as
    :func:`~.kernels.drum_advance`.
    """
    n = R1.shape[0]
    n_phi = vol1.shape[1]
    dphi = _TWO_PI / n_phi
    step = theta_max / (table.shape[1] - 1)
    h = np.empty(n)
    af = np.empty(n + 1)
    theta = np.empty(n)
    phi1 = np.empty(n)
    F1 = np.empty(n + 1)
    F2 = np.empty(n + 1)
    Q1 = np.empty(n + 1)
    Q2 = np.empty(n + 1)
    FP = np.empty(n + 1)
    before = np.empty(n)
    stops = np.full(n, stop)
    perc = law and speed > 0.0
    inv_ds = 1.0 / ds  # products, not quotients, in the loops over cells
    screen = P1 if perc else R1
    steps = 0
    while t < t_end and steps < max_steps:
        # ---- angle (Rouy-Tourin upwinded on the chord), composition
        hmax = 0.0
        af[0] = beta
        af[n] = beta
        for k in range(n):
            h[k] = (sub1[k] + sub2[k] + lay1[k] + lay2[k]) * inv_ds
            hmax = max(hmax, h[k])
            if k > 0:
                af[k] = beta + math.atan((h[k] - h[k - 1]) * inv_ds)
        for k in range(n):
            theta[k] = max(af[k], -af[k + 1], 0.0)
            s = lay1[k] + lay2[k]
            if s > 0.0:
                phi1[k] = lay1[k] / s
            else:
                r = R1[k] + R2[k]
                phi1[k] = R1[k] / r if r > 0.0 else 0.5
        if law and start >= 0.0:
            hysteresis_stops(theta, flowing, stop, start, stops)
        dt = drum_limit(drum_fast_dt(h, af, R1, R2, ds, v, gamma, cfl, cfl_uphill, law and thick,
                                     shear, floor_speed if law else v),
                        ds, cfl, dphi, omega, advect, e, hmax)
        dt = land_on(t, dt, t_end)
        t_new = t_end if t + dt >= t_end else t + dt
        # ---- rolling fluxes through the faces (old R), towards -s; the lower end open
        for k in range(1, n):
            j = k if af[k] >= 0.0 else k - 1
            u = flow_speeds(thick, v, shear, R1[j] + R2[j])[0] if law else v
            if j != k:
                u = -u
            F1[k] = u * R1[j]
            F2[k] = u * R2[j]
        F1[n] = 0.0
        F2[n] = 0.0
        u = flow_speeds(thick, v, shear, R1[0] + R2[0])[0] if law else v
        F1[0] = u * R1[0]
        F2[0] = u * R2[0]
        if advect:
            _store_fluxes(h, sub1, sub2, lay1, lay2, dt, omega, e, advect, Q1, Q2)
        if perc:
            _percolation_fluxes(af, R1, R2, P1, v, thick, shear, FP)
        # ---- the exchange integrated over the step, settled with the store; the update
        c = dt / ds
        for k in range(n):
            r1 = R1[k]
            r2 = R2[k]
            s1 = (F1[k + 1] - F1[k]) * inv_ds
            s2 = (F2[k + 1] - F2[k]) * inv_ds
            if r1 == 0.0 and r2 == 0.0 and s1 == 0.0 and s2 == 0.0:
                q1 = 0.0
                q2 = 0.0
            else:
                if law:
                    dr1, dr2 = exact_change_flow(table, theta_max, step, theta[k], phi1[k], r1,
                                                 r2, s1, s2, lam, dt, depth, stops[k], gamma,
                                                 screen[k] if perc else -1.0)
                else:
                    dr1, dr2 = exact_change(table, theta_max, step, theta[k], phi1[k], r1, r2,
                                            s1, s2, lam, dt)
                q1 = (dr1 - dt * s1) * ds
                q2 = (dr2 - dt * s2) * ds
            o1, o2 = _settle(k, q1, q2, lay1, lay2, sub1, sub2, layer_volume)
            if perc:  # P1 with the small grains: laid ones take P1 / R1 (old R1)
                share = min(P1[k] / r1, 1.0) if (o1 < 0.0 and r1 > 0.0) else 0.0
                P1[k] = max(P1[k] + c * (FP[k + 1] - FP[k]) + o1 / ds * share, 0.0)
            R1[k] = r1 + (c * (F1[k + 1] - F1[k]) + o1 * inv_ds)
            R2[k] = r2 + (c * (F2[k + 1] - F2[k]) + o2 * inv_ds)
        lay1[0] += dt * F1[0]
        lay2[0] += dt * F2[0]
        # ---- slides (the reference step's rule)
        _slides(h, af, slide, beta, ds, R1, R2, lay1, lay2, sub1, sub2, layer_volume)
        # ---- store advection (off unless ``advect``)
        if advect:
            for k in range(1, n):
                if Q1[k] == 0.0 and Q2[k] == 0.0:
                    continue
                j = k - 1 if Q1[k] + Q2[k] > 0.0 else k
                dst = k if j == k - 1 else k - 1
                t1, t2 = _take_store(j, abs(Q1[k]), abs(Q2[k]), sub1, sub2, lay1, lay2)
                sub1[dst] += t1
                sub2[dst] += t2
        if perc:
            before[:] = R1
        _cross_fast(vol1, vol2, sub1, sub2, lay1, lay2, R1, R2, a0, area, up_ptr, up_col, up_w,
                    dn_ptr, dn_col, dn_w, ds, omega * t, omega * t_new)
        if perc:  # rolling grains the bed took: P1 in proportion; then the relaxation
            for k in range(n):
                if R1[k] < before[k]:
                    P1[k] *= max(R1[k], 0.0) / before[k]
            percolation_relax(R1, R2, P1, speed, dt)
        t = t_new
        steps += 1
        for k in range(n):
            _normalise(k, lay1, lay2, sub1, sub2, layer_volume)
            if not (math.isfinite(R1[k]) and math.isfinite(R2[k]) and R1[k] >= -1e-12
                    and R2[k] >= -1e-12 and math.isfinite(sub1[k] + sub2[k] + lay1[k]
                                                          + lay2[k])):
                return t, steps, BROKEN, k
    return t, steps, (OK if t >= t_end else PAUSED), -1
