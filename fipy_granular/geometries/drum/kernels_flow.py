"""The drum's compiled step with a flow law (docs/model.md, section 6.10, "The drum").

:func:`drum_advance_flow` is :func:`~.kernels.drum_advance` with the rolling
layer of a :class:`~fipy_granular.physics.flow.FlowLaw`:

- the face fluxes carry ``u(R) R_a`` of the upper cell, with the law's mean
  speed ``u`` (:func:`~fipy_granular.numerics.stepping.flow_speeds`: v for the
  thin law, ``shear R / 2`` for the thick law, total flux ``shear R^2 / 2``);
  the grains that reach the lower end leave the lowest cell at the same speed;
- the exchange is that of the flow law
  (:func:`~fipy_granular.numerics.kernel.exchange_rates_flow`: the sublayer cap
  ``min(R, l) / R`` and the stopping rate below ``stop_angle``);
- the step is :func:`~fipy_granular.numerics.stepping.flow_stable_dt` (the wave
  speed ``shear R`` in the convection limit, at least ``floor_speed``) with the
  drum's limits (:func:`~fipy_granular.numerics.stepping.drum_limit`);
- finite-rate percolation (docs/model.md, sections 6.10.1 and 6.10.4): the screening
  reads the percolated small grains ``P1``, carried through the drum's faces with the
  small grains (:func:`_percolation_fluxes`: the upwind faces of the rolling update,
  by the angle, and the lower end's outflow, which the silo's
  :func:`~fipy_granular.numerics.flow_state.percolation_transport` does not have), taking
  ``P_1 / R_1`` of the small grains the exchange lays and of the rolling grains the bed
  takes where it passes the chord (grains a slide sets rolling arrive unsorted), and
  relaxed by the silo's :func:`~fipy_granular.numerics.flow_state.percolation_relax`;
- hysteresis (sections 6.10.2 and 6.10.4): each cell's ``flowing`` and its stopping angle
  from the silo's :func:`~fipy_granular.numerics.flow_state.hysteresis_stops`.

Everything else (settling with the store, slides, advection of the store, the
bed passing the chord, the surface layer) is the thin step's, with its
helpers.  The paper's law (thin, no cap, no stopping) never comes here: it
runs :func:`~.kernels.drum_advance`, bit for bit as before.
"""

import math

import numpy as np

from ..._jit import njit
from ...numerics.flow_state import hysteresis_stops, percolation_relax
from ...numerics.kernel import exchange_rates_flow
from ...numerics.stepping import (BROKEN, OK, PAUSED, drum_limit, flow_speeds, flow_stable_dt,
                                  land_on)
from .kernels import (_fill_falling, _give_rising, _normalise, _settle, _slides,
                      _sweep_overlap, _take_store, arc_inside)

__all__ = ["drum_advance_flow"]

_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _store_fluxes(h, sub1, sub2, lay1, lay2, dt, omega, e, advect, Q1, Q2):
    """The store carried along the chord over a step, ``Omega (e h - h^2/2)`` upwind
    (:func:`~.kernels.drum_advance`'s rule; zero unless ``advect``)."""
    n = h.shape[0]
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
            u = 0.0
        tot = sub1[j] + sub2[j] + lay1[j] + lay2[j]
        if u == 0.0 or tot <= 0.0 or not advect:
            Q1[k] = 0.0
            Q2[k] = 0.0
            continue
        vol = abs(dt * omega * u * h[j])
        fr = min(vol / tot, 1.0)
        sgn = 1.0 if u > 0.0 else -1.0
        Q1[k] = sgn * fr * (sub1[j] + lay1[j])
        Q2[k] = sgn * fr * (sub2[j] + lay2[j])


@njit(cache=True)
def _cross_chord(vol1, vol2, sub1, sub2, lay1, lay2, R1, R2, a0, area, up_ptr, up_col, up_w,
                 dn_ptr, dn_col, dn_w, ds, rot0, rot1):
    """The bed passes the chord between the rotations ``rot0`` and ``rot1`` (the thin
    step's rule: rising cells give their grains to the store, falling cells are filled
    from the store, the layer, then the rolling grains)."""
    n_rho, n_phi = vol1.shape
    dphi = _TWO_PI / n_phi
    sweep = rot1 - rot0
    for i in range(n_rho):
        if not (0.0 < a0[i] < math.pi):
            continue
        A = area[i]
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


@njit(cache=True)
def _percolation_fluxes(af, R1, R2, P1, v, thick, shear, FP):
    """The face fluxes of ``P1`` (towards -s), those of the rolling update carrying ``P_1``
    instead of ``R_1``: face k (``1 <= k < n``) carries ``u(R_j) P_1,j`` of its upwind cell
    j (``j = k`` where ``af_k >= 0``), the lower end the lowest cell's outflow, the upper
    end nothing."""
    n = R1.shape[0]
    for k in range(1, n):
        j = k if af[k] >= 0.0 else k - 1
        u = flow_speeds(thick, v, shear, R1[j] + R2[j])[0]
        FP[k] = u * P1[j] if j == k else -u * P1[j]
    FP[n] = 0.0
    FP[0] = flow_speeds(thick, v, shear, R1[0] + R2[0])[0] * P1[0]


@njit(cache=True)
def drum_advance_flow(vol1, vol2, sub1, sub2, lay1, lay2, R1, R2,
                      a0, area, up_ptr, up_col, up_w, dn_ptr, dn_col, dn_w,
                      table, theta_max, lam, ds, v, gamma, omega, e, beta, slide, advect, cfl,
                      gamma_dt, layer_volume, t, t_end, max_steps, thick, shear, depth, stop,
                      floor_speed, speed, start, P1, flowing):
    """:func:`~.kernels.drum_advance` with a flow law (see the module docstring).

    ``thick`` and ``shear`` the velocity law, ``depth`` the exchange depth l (``inf``:
    the whole layer), ``stop`` the stopping angle (radians; negative: none),
    ``floor_speed`` the least wave speed of the step
    (:func:`~fipy_granular.numerics.stepping.drum_floor_speed`), ``speed`` the percolation
    speed (0: the paper's instant screening, ``P1`` not read), ``start`` the starting angle
    (radians; negative: no hysteresis, ``flowing`` not read); ``P1`` and ``flowing`` the
    per-cell state, updated in place.  Returns ``(t, steps, status, where)`` as there.
    """
    n = R1.shape[0]
    n_phi = vol1.shape[1]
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
    FP = np.empty(n + 1)
    before = np.empty(n)
    stops = np.full(n, stop)
    screen = P1 if speed > 0.0 else R1  # R1: the paper's instant screening, the same bits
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
        if start >= 0.0:
            hysteresis_stops(theta, flowing, stop, start, stops)
        fastest = exchange_rates_flow(theta, phi1, R1, R2, table, theta_max, lam, depth, stop,
                                      gamma, G1, G2, screen, stops)
        dt = drum_limit(flow_stable_dt(R1, R2, ds, v, gamma, cfl, gamma_dt, fastest, thick,
                                       shear, floor_speed), ds, cfl, dphi, omega, advect, e, hmax)
        dt = land_on(t, dt, t_end)
        t_new = t_end if t + dt >= t_end else t + dt
        # ---- rolling fluxes through the faces (old R), the law's mean speed, towards -s
        for k in range(1, n):
            j = k if af[k] >= 0.0 else k - 1
            u = flow_speeds(thick, v, shear, R1[j] + R2[j])[0]
            sign = 1.0 if j == k else -1.0
            F1[k] = sign * u * R1[j]
            F2[k] = sign * u * R2[j]
        F1[n] = 0.0
        F2[n] = 0.0
        u = flow_speeds(thick, v, shear, R1[0] + R2[0])[0]
        F1[0] = u * R1[0]  # the lower end: grains stop there (captured below)
        F2[0] = u * R2[0]
        _store_fluxes(h, sub1, sub2, lay1, lay2, dt, omega, e, advect, Q1, Q2)
        if speed > 0.0:
            _percolation_fluxes(af, R1, R2, P1, v, thick, shear, FP)
        # ---- exchange settled with the store, then the rolling update
        c = dt / ds
        for k in range(n):
            o1, o2 = _settle(k, G1[k] * dt * ds, G2[k] * dt * ds, lay1, lay2, sub1, sub2,
                             layer_volume)
            if speed > 0.0:  # P1 with the small grains: laid ones take P1 / R1 (old R1)
                share = min(P1[k] / R1[k], 1.0) if (o1 < 0.0 and R1[k] > 0.0) else 0.0
                P1[k] = max(P1[k] + c * (FP[k + 1] - FP[k]) + o1 / ds * share, 0.0)
            R1[k] += c * (F1[k + 1] - F1[k]) + o1 / ds
            R2[k] += c * (F2[k + 1] - F2[k]) + o2 / ds
        lay1[0] += dt * F1[0]
        lay2[0] += dt * F2[0]
        # ---- slides (the thin step's rule)
        _slides(h, af, slide, beta, ds, R1, R2, lay1, lay2, sub1, sub2, layer_volume)
        # ---- store advection: out of the donor proportionally, into the layer and store
        for k in range(1, n):
            if Q1[k] == 0.0 and Q2[k] == 0.0:
                continue
            j = k - 1 if Q1[k] + Q2[k] > 0.0 else k
            dst = k if j == k - 1 else k - 1
            t1, t2 = _take_store(j, abs(Q1[k]), abs(Q2[k]), sub1, sub2, lay1, lay2)
            sub1[dst] += t1
            sub2[dst] += t2
        if speed > 0.0:
            before[:] = R1
        _cross_chord(vol1, vol2, sub1, sub2, lay1, lay2, R1, R2, a0, area, up_ptr, up_col, up_w,
                     dn_ptr, dn_col, dn_w, ds, omega * t, omega * t_new)
        if speed > 0.0:  # rolling grains the bed took: P1 in proportion; then the relaxation
            for k in range(n):
                if R1[k] < before[k]:
                    P1[k] *= max(R1[k], 0.0) / before[k]
            percolation_relax(R1, R2, P1, speed, dt)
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
