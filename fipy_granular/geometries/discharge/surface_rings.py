"""The surface flow on a cylinder's discharge: :mod:`.surface` on rings (docs/model.md, 5.4).

The cylinder's own compiled pieces, called: :func:`~fipy_granular.numerics.rings.exact_exchange`
(the exchange integrated exactly, the radial convection as its source),
:func:`~fipy_granular.numerics.rings.update_surface`,
:func:`~fipy_granular.numerics.stepping.fast_dt_rings`, with
:func:`~fipy_granular.numerics.kernel.downhill_angle`,
:func:`~fipy_granular.numerics.deposit.surface_composition` and
:func:`~fipy_granular.numerics.deposit.exchange_all` as in the 2-D cell.
The rolling layers ``R_a`` are thicknesses (per unit area of a ring, as in
a cylinder's fill); the cells' books are true volumes, so the deposit's
rules are applied ring by ring with that ring's surface layer volume
``surface_layer A_i`` (the exchanged thicknesses times ``A_i``): each species
is conserved to round-off.  No influx.
"""

import numpy as np

from ..._jit import njit
from ...numerics.deposit import exchange_all, surface_composition
from ...numerics.kernel import downhill_angle
from ...numerics.rings import exact_exchange, update_surface
from ...numerics.stepping import THETA_MAX, fast_dt_rings
from .bounds import column_sums
from .kernels import _pull_top, _push_top
from .surface import FAST_CFL, FAST_UPHILL, lift_layer

__all__ = ["seed_rings", "surface_dt_rings", "surface_step_rings"]


@njit(cache=True)
def _heights(m1, m2, area, h, base, lim):
    """``h_i = sum_j (m_1 + m_2)_{ji} / A_i + base_i`` (the rows from ``lim[0]`` up hold
    nothing)."""
    column_sums(m1, m2, lim[0], h)
    for i in range(m1.shape[1]):
        h[i] = h[i] / area[i] + base[i]


@njit(cache=True)
def seed_rings(m1, m2, dr, area, tan_start, tol, max_passes, R1, R2, h, base, lim):
    """:func:`.surface.seed_avalanches` on rings: where a face is steeper than the start
    slope by more than ``tol``, ``excess / (1/A_donor + 1/A_receiver)`` of the higher ring's
    top is set rolling there (``R_a += V_a / A_donor``); returns the volume."""
    _heights(m1, m2, area, h, base, lim)
    nx = m1.shape[1]
    total = 0.0
    for p in range(max_passes):
        moved = False
        for k in range(1, nx):
            i = k if p % 2 == 0 else nx - k
            diff = h[i] - h[i - 1]
            excess = abs(diff) - dr * tan_start
            if excess <= tol:
                continue
            donor, other = (i, i - 1) if diff > 0.0 else (i - 1, i)
            r1, r2 = _pull_top(m1, m2, donor, excess / (1.0 / area[donor] + 1.0 / area[other]),
                               lim)
            if r1 + r2 <= 0.0:
                continue
            R1[donor] += r1 / area[donor]
            R2[donor] += r2 / area[donor]
            h[donor] -= (r1 + r2) / area[donor]
            total += r1 + r2
            moved = True
        if not moved:
            break
    return total


@njit(cache=True)
def surface_dt_rings(m1, m2, R1, R2, dr, v, gamma, small_angle, h, base, face_area, area,
                     lim):
    """The surface flow's step on rings (:func:`~fipy_granular.numerics.stepping.fast_dt_rings`
    with the fill's default controls); inf when nothing rolls."""
    _heights(m1, m2, area, h, base, lim)
    for i in range(R1.shape[0]):
        if R1[i] + R2[i] > 0.0:
            return fast_dt_rings(h, R1, R2, dr, v, gamma, FAST_CFL, FAST_UPHILL, face_area,
                                 area, small_angle)
    return np.inf


@njit(cache=True)
def surface_step_rings(m1, m2, cap, R1, R2, dr, dt, table, lam, v, small_angle, layer,
                       h, theta, phi1, q1, q2, G1, G2, layer1, layer2, layert, colvol, top, tsum,
                       work, base, face_area, area, lim):
    """:func:`.surface.surface_step` on rings; ``layer`` the surface layer's thickness.
    Returns the ring that overflowed the silo's top (-1: none)."""
    ny, nx = m1.shape
    lift_layer(m1, m2, layer, area, lim, layer1, layer2, layert, colvol, top)
    for i in range(nx):
        h[i] = (colvol[i] + layer1[i] + layer2[i]) / area[i] + base[i]
    downhill_angle(h, dr, small_angle, theta)
    surface_composition(layer1, layer2, R1, R2, phi1)
    exact_exchange(h, theta, phi1, R1, R2, table, THETA_MAX, lam, dt, v, 0.0, 0.0, face_area,
                   area, work, q1, q2)
    bad = -1
    for i in range(nx):  # ring by ring: true volumes, that ring's surface layer
        q1[i] *= area[i]
        q2[i] *= area[i]
        b = exchange_all(q1[i:i + 1], q2[i:i + 1], 0.0, layer * area[i], layer1[i:i + 1],
                         layer2[i:i + 1], layert[i:i + 1], m1[:, i:i + 1], m2[:, i:i + 1],
                         tsum[:, i:i + 1], cap[:, i:i + 1], colvol[i:i + 1], top[i:i + 1],
                         G1[i:i + 1], G2[i:i + 1])
        if b >= 0 and bad < 0:
            bad = i
        G1[i] = G1[i] / (dt * area[i])
        G2[i] = G2[i] / (dt * area[i])
    for i in range(nx):  # what the exchange laid on the tops: up to its top cell
        lim[1 + i] = max(lim[1 + i], top[i] + 1)
        lim[0] = max(lim[0], lim[1 + i])
    update_surface(h, R1, R2, G1, G2, dt, v, 0.0, 0.0, face_area, area, work)
    for i in range(nx):
        if _push_top(m1, m2, cap, i, layer1[i], layer2[i], lim) > 1e-12 * cap[ny - 1, i] and \
                bad < 0:
            bad = i
    return bad
