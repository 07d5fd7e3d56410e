"""The surface flow of a discharge: grains rolling down the free surface, segregating.

The fill's surface flow (docs/model.md, sections 2 and 6; eqs. dot_R, dot_h
and canonical of the paper) runs on the discharge's free surface, through
the silo's own compiled pieces, called, not copied:
:func:`~fipy_granular.numerics.kernel.downhill_angle`,
:func:`~fipy_granular.numerics.deposit.surface_composition`,
:func:`~fipy_granular.numerics.kernel.exact_exchange` (the exchange
integrated exactly over a step, the fill's ``stepping = "fast"``),
:func:`~fipy_granular.numerics.deposit.exchange_all` (the static surface
eroded and rebuilt: erosion from the surface layer, then the stack; capture
laid at the captured composition) and
:func:`~fipy_granular.numerics.kernel.update_surface` (convection downhill at
v), with the step limit :func:`~fipy_granular.numerics.stepping.fast_dt`.
No influx: every rolling grain comes from the static surface.

A step of :func:`surface_step` (docs/model.md, section 5.4):

1. **Start of an avalanche**: where a face of the top surface ``h_i =
   sum_j (m_1 + m_2)_{ji} / dx`` is steeper than the start angle (the
   mixture's steepest repose angle, beyond which no static surface of any
   composition stands) by more than :data:`~.kernels.SLIDE_TOLERANCE`, half
   the excess is taken from the higher column's top (its cells'
   composition) and set rolling there (``R_a += volume_a / dx``).  In the
   canonical model nothing erodes where nothing rolls (``Gamma`` is
   proportional to R): this is the seed; the exchange does the rest.
2. The top ``layer_volume`` of each column (one grain) is taken as the
   static surface layer whose composition the exchange sees, the rest is
   the stack; ``top`` and ``colvol`` are the stack's books for
   :func:`~fipy_granular.numerics.deposit.exchange_all`.
3. Exchange and convection over ``dt``, as in a fill (J = 0).
4. The surface layer is laid back on its column's top.

What rolls is part of the silo's contents (``R_a dx`` per column) until it
is captured; it leaves through the outlet only after capture, carried by
the bulk.  Each species is conserved to round-off.
"""

import numpy as np

from ..._jit import njit
from ...numerics.deposit import exchange_all, surface_composition
from ...numerics.kernel import downhill_angle, exact_exchange, update_surface
from ...numerics.stepping import THETA_MAX, fast_dt
from .bounds import column_sums
from .kernels import _pull_top, _push_top

__all__ = ["surface_step", "surface_dt", "seed_avalanches", "lift_layer", "FAST_CFL",
           "FAST_UPHILL"]

#: the fill's default step control of ``stepping = "fast"`` (the silo's fast_cfl, fast_uphill)
FAST_CFL, FAST_UPHILL = 1.0, 0.8


@njit(cache=True)
def _heights(m1, m2, dx, h, base, lim):
    """``h_i = sum_j (m_1 + m_2)_{ji} / dx + base_i`` (the rows from ``lim[0]`` up hold
    nothing: :func:`~.bounds.column_sums`)."""
    column_sums(m1, m2, lim[0], h)
    for i in range(m1.shape[1]):
        h[i] = h[i] / dx + base[i]


@njit(cache=True)
def seed_avalanches(m1, m2, dx, tan_start, tol, max_passes, R1, R2, h, base, lim):
    """Step 1 of :func:`surface_step`: set rolling what stands steeper than ``tan_start``.

    Faces swept forwards then backwards until none is steeper by more than
    ``tol`` (or ``max_passes`` sweeps); returns the volume set rolling.
    """
    _heights(m1, m2, dx, h, base, lim)
    nx = m1.shape[1]
    total = 0.0
    for p in range(max_passes):
        moved = False
        for k in range(1, nx):
            i = k if p % 2 == 0 else nx - k
            diff = h[i] - h[i - 1]
            excess = abs(diff) - dx * tan_start
            if excess <= tol:
                continue
            donor = i if diff > 0.0 else i - 1
            r1, r2 = _pull_top(m1, m2, donor, 0.5 * excess * dx, lim)
            if r1 + r2 <= 0.0:
                continue
            R1[donor] += r1 / dx
            R2[donor] += r2 / dx
            h[donor] -= (r1 + r2) / dx
            total += r1 + r2
            moved = True
        if not moved:
            break
    return total


@njit(cache=True)
def surface_dt(m1, m2, R1, R2, dx, v, gamma, small_angle, h, base, lim):
    """The surface flow's step limit (:func:`~fipy_granular.numerics.stepping.fast_dt` with
    the fill's default controls) on the current top surface; inf when nothing rolls.
    ``base``: the floor's height under each column; the rows from ``lim[0]`` up hold
    nothing."""
    _heights(m1, m2, dx, h, base, lim)
    rolling = False
    for i in range(R1.shape[0]):
        if R1[i] + R2[i] > 0.0:
            rolling = True
            break
    if not rolling:
        return np.inf
    return fast_dt(h, R1, R2, dx, v, gamma, FAST_CFL, FAST_UPHILL, small_angle)


#: ``area`` of :func:`lift_layer` on the slab (none: every column's layer is ``layer_volume``)
_SLAB = np.zeros(0)


@njit(cache=True)
def lift_layer(m1, m2, layer_volume, area, lim, layer1, layer2, layert, colvol, top):
    """Lift the surface layer off each column's top (``layer_volume``, times ``area[i]`` on
    rings; ``area`` empty on the slab) into ``layer_a``, and sum what stays: ``colvol`` and
    the top holding row ``top`` of each column (row by row, each column from the floor up;
    the rows from ``lim[0]`` up hold nothing)."""
    nx = m1.shape[1]
    for i in range(nx):
        vol = layer_volume if area.shape[0] == 0 else layer_volume * area[i]
        l1, l2 = _pull_top(m1, m2, i, vol, lim)
        layer1[i] = l1
        layer2[i] = l2
        layert[i] = 0.0
        colvol[i] = 0.0
        top[i] = 0
    for j in range(lim[0]):
        for i in range(nx):
            c = m1[j, i] + m2[j, i]
            colvol[i] += c
            if c > 0.0:
                top[i] = j


@njit(cache=True)
def surface_step(m1, m2, cap, R1, R2, dx, dt, t, table, lam, v, small_angle, layer_volume,
                 h, theta, phi1, q1, q2, G1, G2, layer1, layer2, layert, colvol, top, tsum,
                 work, base, lim):
    """Steps 2-4 of the module's step over ``dt`` (the seed, step 1, comes first).

    ``m_a`` (ny, nx) the cells' volumes, ``R_a`` (nx,) the rolling layers;
    the rest is scratch; the rows from ``lim[0]`` up hold nothing (kept so).
    Returns the column that overflowed the silo's top (-1: none).
    """
    nx = m1.shape[1]
    lift_layer(m1, m2, layer_volume, _SLAB, lim, layer1, layer2, layert, colvol, top)
    for i in range(nx):
        h[i] = (colvol[i] + layer1[i] + layer2[i]) / dx + base[i]
    downhill_angle(h, dx, small_angle, theta)
    surface_composition(layer1, layer2, R1, R2, phi1)
    exact_exchange(h, theta, phi1, R1, R2, table, THETA_MAX, lam, dt, dx, v, 0.0, 0.0, q1, q2)
    bad = exchange_all(q1, q2, t + dt, layer_volume, layer1, layer2, layert, m1, m2, tsum,
                       cap, colvol, top, G1, G2)
    for i in range(nx):  # what the exchange laid on the tops: up to its top cell
        lim[1 + i] = max(lim[1 + i], top[i] + 1)
        lim[0] = max(lim[0], lim[1 + i])
    for i in range(nx):
        G1[i] = G1[i] / (dt * dx)
        G2[i] = G2[i] / (dt * dx)
    update_surface(h, R1, R2, G1, G2, dt, dx, v, 0.0, 0.0, work)
    for i in range(nx):
        if _push_top(m1, m2, cap, i, layer1[i], layer2[i], lim) > 1e-12 * cap[0, i] and \
                bad < 0:
            bad = i
    return bad

