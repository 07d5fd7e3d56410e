"""The compiled loop of a discharge: advection, the outlet, and the free surface.

A step (docs/model.md, section 5.4), from the state only (so pausing and
resuming change nothing):

1. with the surface flow on (``sp[0] != 0``; on rings :mod:`.surface_rings`): the seed
   (:func:`~.surface.seed_avalanches`), then the step ``dt`` = the smaller
   of the advection's (``dt_step``, :func:`~.kernels.stable_dt`) and the
   surface flow's (:func:`~.surface.surface_dt`), landing on ``t_end``,
   then the surface flow over dt (:func:`~.surface.surface_step`);
2. the advection of the bulk and the outlet (:func:`~.kernels.sweep`);
3. with the surface flow off: the slides (:func:`~.kernels.slide`; what
   slides keeps its composition, no segregation) where ``tan_repose >= 0``.
"""

import numpy as np

from ..._jit import njit
from ...numerics.stepping import land_on
from .bounds import occupied_rows
from .kernels import (BROKEN, EMPTY_FRACTION, OK, PAUSED, SLIDE_PASSES, SLIDE_TOLERANCE,
                      outlet_composition, slide, slide_rings, sweep)
from .surface import seed_avalanches, surface_dt, surface_step
from .surface_rings import seed_rings, surface_dt_rings, surface_step_rings

__all__ = ["advance_discharge", "surface_params"]


def surface_params(mixture=None, layer_volume=0.0, small_angle=False):
    """``(table, sp)`` of :func:`advance_discharge`: the mixture's collision table and
    ``sp = (on, lambda, v, gamma, small_angle, layer_volume)`` (off without a mixture)."""
    if mixture is None:
        return np.zeros((6, 2)), np.zeros(6)
    from ...numerics.stepping import THETA_MAX
    return (mixture.collision_table(theta_max=THETA_MAX),
            np.array([1.0, mixture.lam, mixture.v, mixture.gamma, float(bool(small_angle)),
                      float(layer_volume)]))


@njit(cache=True)
def advance_discharge(m1, m2, cap, U, W, dt_step, t, t_end, max_steps, step0, out, filled,
                      dx, tan_repose, kind, records, recorded, start, until, R1, R2, table,
                      sp, area, krow, base):
    """Step from t to ``t_end`` (at most ``max_steps``); returns ``(t, steps, status, where)``.

    ``out`` holds ``(discharged_1, discharged_2)``; ``filled`` the initial
    total; ``R1, R2`` the rolling layers (the surface flow, ``sp``, see
    :func:`surface_params`; ``tan_repose`` is then the avalanches' start
    slope; ``area`` the rings' areas of a cylinder, empty in the 2-D
    cell; ``krow`` each column's floor face, ``base`` its height).  Once
    the silo holds less than :data:`~.kernels.EMPTY_FRACTION` of it, a
    step goes straight to ``t_end`` and changes nothing.  After a step that
    reaches the next record time (``start + k (until - start) /
    (len(records) - 1)``) the row ``(t, discharged_1, discharged_2, phi_1
    leaving)`` is recorded.  Status :data:`~.kernels.BROKEN` (``where`` the
    flat cell index, or ``ny nx + i`` for column i's rolling layer) if a
    volume turned
    negative or a cell overfilled beyond round-off.
    """
    ny, nx = m1.shape
    a = np.empty((ny, nx))
    rho = np.empty((ny, nx))
    phi = np.empty((ny, nx))
    g = np.empty((ny + 1, nx + 1))
    g1 = np.empty((ny + 1, nx + 1))
    tsum = np.zeros((ny, nx))
    h = np.empty(nx)
    theta = np.empty(nx)
    ph = np.empty(nx)
    q1 = np.empty(nx)
    q2 = np.empty(nx)
    G1 = np.empty(nx)
    G2 = np.empty(nx)
    l1 = np.empty(nx)
    l2 = np.empty(nx)
    lt = np.empty(nx)
    colvol = np.empty(nx)
    top = np.empty(nx, dtype=np.int64)
    work = np.empty(2 * (nx + 1))
    flow = sp[0] != 0.0
    small = sp[4] != 0.0
    rings = area.shape[0] == nx
    face_area = 2.0 * np.pi * np.arange(nx + 1) * dx  # a cylinder's (per unit height)
    n_rec = records.shape[0] - 1
    lim = np.empty(nx + 1, dtype=np.int64)  # what the columns hold (bounds.occupied_rows)
    occupied_rows(m1, m2, lim)
    scratch = np.empty(nx, dtype=np.int64)
    steps = 0
    while t < t_end and steps < max_steps:
        remaining = filled - out[0] - out[1]
        if remaining <= EMPTY_FRACTION * filled:
            dt = t_end - t
        elif flow and rings:
            seed_rings(m1, m2, dx, area, tan_repose, SLIDE_TOLERANCE * dx, SLIDE_PASSES, R1, R2,
                       h, base, lim)
            dt = land_on(t, min(dt_step, surface_dt_rings(m1, m2, R1, R2, dx, sp[2], sp[3],
                                                          small, h, base, face_area, area,
                                                          lim)),
                         t_end)
            bad = surface_step_rings(m1, m2, cap, R1, R2, dx, dt, table, sp[1], sp[2], small,
                                     sp[5], h, theta, ph, q1, q2, G1, G2, l1, l2, lt, colvol,
                                     top, tsum, work, base, face_area, area, lim)
            if bad >= 0:
                return t, steps, BROKEN, ny * nx + bad
            sweep(m1, m2, cap, U, W, dt, (step0 + steps) % 2 == 1, kind, a, rho, phi, g, g1,
                  out, krow, lim, scratch)
        elif flow:
            seed_avalanches(m1, m2, dx, tan_repose, SLIDE_TOLERANCE * dx, SLIDE_PASSES, R1, R2,
                            h, base, lim)
            dt = land_on(t, min(dt_step, surface_dt(m1, m2, R1, R2, dx, sp[2], sp[3], small,
                                                    h, base, lim)), t_end)
            bad = surface_step(m1, m2, cap, R1, R2, dx, dt, 0.0, table, sp[1], sp[2], small,
                               sp[5], h, theta, ph, q1, q2, G1, G2, l1, l2, lt, colvol, top,
                               tsum, work, base, lim)
            if bad >= 0:
                return t, steps, BROKEN, ny * nx + bad
            sweep(m1, m2, cap, U, W, dt, (step0 + steps) % 2 == 1, kind, a, rho, phi, g, g1,
                  out, krow, lim, scratch)
        else:
            dt = land_on(t, dt_step, t_end)
            sweep(m1, m2, cap, U, W, dt, (step0 + steps) % 2 == 1, kind, a, rho, phi, g, g1,
                  out, krow, lim, scratch)
            if tan_repose >= 0.0 and area.shape[0] == nx:  # a cylinder's rings
                slide_rings(m1, m2, cap, dx, area, tan_repose, SLIDE_TOLERANCE * dx,
                            SLIDE_PASSES, h, lim)
            elif tan_repose >= 0.0:
                slide(m1, m2, cap, dx, tan_repose, SLIDE_TOLERANCE * dx, SLIDE_PASSES, h, base,
                      lim)
        t = t_end if t + dt >= t_end else t + dt
        steps += 1
        for j in range(lim[0]):  # the rows above hold exactly 0: nothing to check
            for i in range(nx):
                v1 = m1[j, i]
                v2 = m2[j, i]
                c = cap[j, i]
                if not (v1 >= -1e-12 * c and v2 >= -1e-12 * c and v1 + v2 <= c * (1 + 1e-9)):
                    return t, steps, BROKEN, j * nx + i
        for i in range(nx):
            if not (R1[i] >= -1e-12 and R2[i] >= -1e-12 and np.isfinite(R1[i] + R2[i])):
                return t, steps, BROKEN, ny * nx + i
        k = recorded[0]
        while k <= n_rec and t >= (start + (until - start) * k / n_rec) * (1 - 1e-12):
            records[k, 0] = t
            records[k, 1] = out[0]
            records[k, 2] = out[1]
            records[k, 3] = outlet_composition(m1, m2, W, krow)
            k += 1
        recorded[0] = k
    return t, steps, (OK if t >= t_end else PAUSED), -1
