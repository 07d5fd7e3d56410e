"""The compiled discharge: the deposit carried by the kinematic field, slides, the outlet.

Each species' volume ``m_a`` per cell of the deposit's (ny, nx) grid moves
with the face fluxes of :class:`~.kinematic.KinematicField` (``U`` through
the vertical faces, towards +x; ``W`` through the horizontal ones,
downwards; both divergence free).  A step (docs/model.md, section 5.4):

1. **Advection**, finite volumes, dimensionally split (x then y on even
   steps, y then x on odd ones), second order with a flux limiter (the
   monotonised central one by default).  The fill ``rho = (m_1 + m_2) / a``
   is reconstructed at each face, the composition ``phi_1 = m_1 / (m_1 +
   m_2)`` too, and the face carries ``F rho_f`` of material of which
   ``phi_f`` is species 1: one flux for both species, so phi stays in
   [0, 1] and a uniform composition stays uniform.  Splitting a
   divergence-free flow into two sweeps makes each sweep compressible; the
   pseudo-density ``a`` (the cell's volume, carried by the same sweeps;
   Easter, Mon. Weather Rev. 121, 297 (1993)) is what ``rho`` is measured
   against, so a full bulk stays full (``rho = 1``) and every sweep is in
   flux form: what leaves a cell enters its neighbour or the outlet.
2. **The outlet**: the floor faces carry ``W[0] rho phi`` of the floor
   row out of the silo (first order), into ``discharged_a``.
3. **Slides** (:func:`slide`): where the top surface ``h_i = sum_j (m_1 +
   m_2) / dx`` is steeper than the repose angle, half the excess between
   two columns moves from the higher column's top down to the lower one's,
   with the composition of the cells it is taken from, face after face
   until no face is steeper.  A stand-in for the surface flow of the full
   model: the segregation of the surface flow during a funnel discharge is
   NOT modelled.

The step ``dt`` (:func:`stable_dt`): in each cell and direction the larger
of the inflow and the outflow moves at most ``cfl`` of the cell's volume in
a step (``cfl <= 0.5``); the field is stationary, so dt is one number.
"""

import math

from ..._jit import njit
from .bounds import bounds_after_sweep, column_sums

__all__ = ["LIMITERS", "stable_dt", "sweep", "slide", "outlet_composition",
           "OK", "PAUSED", "BROKEN", "EMPTY_FRACTION"]

#: the flux limiters: name -> code of :func:`_psi`
LIMITERS = {"upwind": 0, "minmod": 1, "van_leer": 2, "mc": 3, "superbee": 4}
#: status of the compiled loop: reached t_end, paused (max_steps), broken state
OK, PAUSED, BROKEN = 0, 1, 3
#: the silo counts as empty when it holds less than this fraction of its initial fill
EMPTY_FRACTION = 1e-9
_TINY = 1e-14  # relative: a cell holding less than this of its volume is empty
#: a face of the top surface steeper than the repose slope by less than this (times dx,
#: in height: 0.01 in the slope's tangent, 0.4 degrees at 40) is left alone; at most this
#: many sweeps of the faces a step (a long slope a little too steep relaxes like a
#: diffusion, over many sweeps: the tolerance keeps it to a few)
SLIDE_TOLERANCE = 1e-2
SLIDE_PASSES = 50


@njit(cache=True, inline="always")
def _psi(r, kind):
    """The flux limiter psi(r) (Sweby's TVD region for every choice)."""
    if r <= 0.0 or kind == 0:
        return 0.0
    if kind == 1:
        return min(r, 1.0)
    if kind == 2:
        return 2.0 * r / (1.0 + r)
    if kind == 3:
        return min(2.0 * r, 0.5 * (1.0 + r), 2.0)
    return max(min(2.0 * r, 1.0), min(r, 2.0))


@njit(cache=True, inline="always")
def _face(qu, qd, quu, c, kind):
    """The limited face value ``q_up + (1 - c) psi(r) (q_down - q_up) / 2``."""
    d = qd - qu
    if d == 0.0:
        return qu
    return qu + 0.5 * (1.0 - c) * _psi((qu - quu) / d, kind) * d


@njit(cache=True, inline="always")
def _face_pair(ru, rd, ruu, pu, pd, puu, flux, dt, a_up, kind):
    """``(rho_f, phi_f)`` at a face with volume flux ``flux`` from the upwind cell.

    ``phi < 0`` marks an empty cell: next to one, phi is taken first order.
    The composition's Courant number is the share of the upwind cell's
    material that crosses the face.
    """
    c = abs(flux) * dt / a_up
    rf = _face(ru, rd, ruu, c, kind)
    if pu < 0.0:
        return 0.0, 0.0
    if pd < 0.0 or puu < 0.0:
        return rf, pu
    cm = min(c * rf / ru, 1.0) if ru > 0.0 else 1.0
    pf = _face(pu, pd, puu, cm, kind)
    return rf, min(max(pf, 0.0), 1.0)


@njit(cache=True)
def _cell_values(m1, m2, a, rho, phi, nrow):
    nx = m1.shape[1]
    for j in range(nrow):
        for i in range(nx):
            tot = m1[j, i] + m2[j, i]
            if tot == 0.0:  # the common empty cell: what the lines below give it
                rho[j, i] = 0.0
                phi[j, i] = -1.0
                continue
            rho[j, i] = tot / a[j, i] if a[j, i] != 0.0 else 0.0  # 0: below a floor
            phi[j, i] = m1[j, i] / tot if tot > _TINY * a[j, i] else -1.0


@njit(cache=True)
def _sweep_x(m1, m2, a, U, dt, kind, rho, phi, g, g1, nrow):
    """The horizontal sweep of the rows below ``nrow`` (those above hold nothing)."""
    nx = m1.shape[1]
    _cell_values(m1, m2, a, rho, phi, nrow)
    for j in range(nrow):
        g[j, 0] = 0.0
        g1[j, 0] = 0.0
        g[j, nx] = 0.0
        g1[j, nx] = 0.0
        for i in range(1, nx):
            F = U[j, i]
            if F == 0.0:
                g[j, i] = 0.0
                g1[j, i] = 0.0
                continue
            if F > 0.0:
                up, dn, uu = i - 1, i, max(i - 2, 0)
            else:
                up, dn, uu = i, i - 1, min(i + 1, nx - 1)
            if phi[j, up] < 0.0:  # an empty upwind cell carries nothing (_face_pair's 0, 0)
                g[j, i] = F * dt * 0.0
                g1[j, i] = 0.0 * g[j, i]
                continue
            rf, pf = _face_pair(rho[j, up], rho[j, dn], rho[j, uu], phi[j, up], phi[j, dn],
                                phi[j, uu], F, dt, a[j, up], kind)
            ft = F * dt * rf
            g[j, i] = ft
            g1[j, i] = ft * pf
        for i in range(nx):
            t1 = g1[j, i] - g1[j, i + 1]
            tt = g[j, i] - g[j, i + 1]
            m1[j, i] += t1
            m2[j, i] += tt - t1
            a[j, i] += dt * (U[j, i] - U[j, i + 1])


@njit(cache=True)
def _sweep_y(m1, m2, a, W, dt, kind, rho, phi, g, g1, out, krow, nrow):
    """The vertical sweep; ``g[j]`` is the downward flux through face j (row j to j - 1).

    Column i's floor is its face ``krow[i]`` (0: the grid's floor; the rows
    beneath are solid): what crosses it leaves the silo.  Only the rows
    below ``nrow`` are visited: those above hold nothing, and the face
    ``nrow`` between two empty rows carries nothing.
    """
    nx = m1.shape[1]
    _cell_values(m1, m2, a, rho, phi, nrow)
    for i in range(nx):  # the floor: first order, out of the silo
        k = krow[i]
        ft = W[k, i] * dt * rho[k, i] if W[k, i] > 0.0 and k < nrow else 0.0
        g[k, i] = ft
        g1[k, i] = ft * phi[k, i] if ft > 0.0 else 0.0
        for jj in range(k):  # below the floor
            g[jj, i] = 0.0
            g1[jj, i] = 0.0
        g[nrow, i] = 0.0  # nothing enters through the top (or from the empty rows above)
        g1[nrow, i] = 0.0
    for j in range(1, nrow):
        for i in range(nx):
            if j <= krow[i]:
                continue
            F = W[j, i]
            if F == 0.0:
                g[j, i] = 0.0
                g1[j, i] = 0.0
                continue
            if F > 0.0:
                up, dn = j, j - 1
                if j + 1 < nrow:
                    ruu, puu = rho[j + 1, i], phi[j + 1, i]
                else:  # above the rows visited (or the top row): empty
                    ruu, puu = 0.0, -1.0
            else:
                up, dn = j - 1, j
                ruu, puu = rho[max(j - 2, 0), i], phi[max(j - 2, 0), i]
            if phi[up, i] < 0.0:  # an empty upwind cell carries nothing (_face_pair's 0, 0)
                g[j, i] = F * dt * 0.0
                g1[j, i] = 0.0 * g[j, i]
                continue
            rf, pf = _face_pair(rho[up, i], rho[dn, i], ruu, phi[up, i], phi[dn, i], puu,
                                F, dt, a[up, i], kind)
            ft = F * dt * rf
            g[j, i] = ft
            g1[j, i] = ft * pf
    for j in range(nrow):
        for i in range(nx):
            if j < krow[i]:
                continue
            t1 = g1[j + 1, i] - g1[j, i]
            tt = g[j + 1, i] - g[j, i]
            m1[j, i] += t1
            m2[j, i] += tt - t1
            a[j, i] += dt * (W[j + 1, i] - W[j, i])
    o1 = 0.0
    o2 = 0.0
    for i in range(nx):
        o1 += g1[krow[i], i]
        o2 += g[krow[i], i] - g1[krow[i], i]
    out[0] += o1
    out[1] += o2


@njit(cache=True)
def stable_dt(U, W, cap, cfl):
    """The step: ``cfl`` times the smallest ``volume / max(inflow, outflow)`` of a cell and
    direction (so a sweep's pseudo-volume stays within ``(1 +- cfl)`` of the cell's)."""
    ny, nx = cap.shape
    worst = 0.0
    for j in range(ny):
        for i in range(nx):
            ux_in = max(U[j, i], 0.0) + max(-U[j, i + 1], 0.0)
            ux_out = max(-U[j, i], 0.0) + max(U[j, i + 1], 0.0)
            wy_in = max(W[j + 1, i], 0.0) + max(-W[j, i], 0.0)
            wy_out = max(W[j, i], 0.0) + max(-W[j + 1, i], 0.0)
            if cap[j, i] == 0.0:  # below a floor
                continue
            rate = max(max(ux_in, ux_out), max(wy_in, wy_out)) / cap[j, i]
            worst = max(worst, rate)
    return cfl / worst if worst > 0.0 else math.inf


@njit(cache=True)
def _pull_top(m1, m2, i, volume, lim):
    """Take ``volume`` from the top of column i (the cells' own composition); its cells from
    row ``lim[1 + i]`` up hold nothing (:func:`~.bounds.occupied_rows`)."""
    r1 = 0.0
    r2 = 0.0
    rem = volume
    for j in range(lim[1 + i] - 1, -1, -1):
        if rem <= 0.0:
            break
        c = m1[j, i] + m2[j, i]
        if c <= 0.0:
            continue
        if rem >= c:
            r1 += m1[j, i]
            r2 += m2[j, i]
            m1[j, i] = 0.0
            m2[j, i] = 0.0
            rem -= c
        else:
            fr = rem / c
            p1 = m1[j, i] * fr
            p2 = min(rem - p1, m2[j, i])
            m1[j, i] -= p1
            m2[j, i] -= p2
            r1 += p1
            r2 += p2
            rem = 0.0
    return r1, r2


@njit(cache=True)
def _push_top(m1, m2, cap, i, a1, a2, lim):
    """Lay ``(a1, a2)`` on column i from its top occupied cell up; returns what did not fit.
    Its cells from row ``lim[1 + i]`` up hold nothing; the bounds
    (:func:`~.bounds.occupied_rows`) are raised past what is laid."""
    ny = m1.shape[0]
    j = max(min(lim[1 + i], ny) - 1, 0)
    while j > 0 and m1[j, i] + m2[j, i] <= 0.0:
        j -= 1
    total = a1 + a2
    while total > 0.0 and j < ny:
        room = cap[j, i] - m1[j, i] - m2[j, i]
        if room > 0.0:
            if total <= room:
                m1[j, i] += a1
                m2[j, i] += a2
                lim[1 + i] = max(lim[1 + i], j + 1)
                lim[0] = max(lim[0], j + 1)
                return 0.0
            fr = room / total
            p1 = a1 * fr
            m1[j, i] += p1
            m2[j, i] += room - p1
            a1 -= p1
            a2 -= room - p1
            total = a1 + a2
            lim[1 + i] = max(lim[1 + i], j + 1)
            lim[0] = max(lim[0], j + 1)
        j += 1
    return total


@njit(cache=True, inline="always")
def _slide_face(m1, m2, cap, dx, tan_repose, tol, h, i, lim):
    """Bring face i (columns i - 1, i) to the repose slope if it is steeper by more than tol."""
    diff = h[i] - h[i - 1]
    excess = abs(diff) - dx * tan_repose
    if excess <= tol:
        return False
    donor, receiver = (i, i - 1) if diff > 0.0 else (i - 1, i)
    r1, r2 = _pull_top(m1, m2, donor, 0.5 * excess * dx, lim)
    rest = _push_top(m1, m2, cap, receiver, r1, r2, lim)
    moved = r1 + r2 - rest
    if rest > 0.0:  # no room (the silo full to its top): back where it came from
        fr = rest / (r1 + r2)
        _push_top(m1, m2, cap, donor, r1 * fr, r2 * fr, lim)
    h[donor] -= moved / dx
    h[receiver] += moved / dx
    return moved > 0.0


@njit(cache=True)
def slide(m1, m2, cap, dx, tan_repose, tol, max_passes, h, base, lim):
    """Let the top surface slide down to the repose angle where it is steeper; returns passes.

    ``h_i = sum_j (m_1 + m_2)_{ji} / dx``.  Where ``|h_i - h_{i-1}|``
    exceeds ``dx tan(theta_r)`` by more than ``tol``, half the excess
    times dx moves from the higher column's top down to the lower column,
    with the composition of the cells it is taken from (which brings that
    face to the repose slope).  The faces are swept forwards, then
    backwards, until no face is steeper (or ``max_passes`` sweeps), so a
    slope of any length relaxes within the step.  Conservative per species.
    ``base`` is the floor's height under each column (0 on a flat floor); the
    rows from ``lim[0]`` up hold nothing (:func:`~.bounds.occupied_rows`).
    """
    nx = m1.shape[1]
    column_sums(m1, m2, lim[0], h)
    for i in range(nx):
        h[i] = h[i] / dx + base[i]
    passes = 0
    while passes < max_passes:
        moved = False
        if passes % 2 == 0:
            for i in range(1, nx):
                moved |= _slide_face(m1, m2, cap, dx, tan_repose, tol, h, i, lim)
        else:
            for i in range(nx - 1, 0, -1):
                moved |= _slide_face(m1, m2, cap, dx, tan_repose, tol, h, i, lim)
        passes += 1
        if not moved:
            break
    return passes


@njit(cache=True)
def outlet_composition(m1, m2, W, krow):
    """phi_1 of what leaves now: ``sum W m_1 / sum W (m_1 + m_2)`` over the floor faces
    (column i's is its face ``krow[i]``, its cell the one above; -1: none)."""
    s1 = 0.0
    s = 0.0
    for i in range(m1.shape[1]):
        k = krow[i]
        s1 += W[k, i] * m1[k, i]
        s += W[k, i] * (m1[k, i] + m2[k, i])
    return s1 / s if s > 0.0 else -1.0


@njit(cache=True)
def sweep(m1, m2, cap, U, W, dt, odd, kind, a, rho, phi, g, g1, out, krow, lim, scratch):
    """The advection of one step (x then y; y then x when ``odd``), what leaves into ``out``.

    ``a`` (the pseudo-volume), ``rho``, ``phi``, ``g``, ``g1`` are scratch.
    The rows from ``lim[0]`` up hold nothing (:func:`~.bounds.occupied_rows`): the
    sweeps visit the rows below it and one more (what a face may carry up);
    what the rows above would compute is exactly nothing.  ``lim`` is
    brought up to date after (:func:`~.bounds.bounds_after_sweep`, ``scratch`` nx
    integers).
    """
    ny, nx = m1.shape
    nrow = min(lim[0] + 1, ny)
    for j in range(nrow):
        for i in range(nx):
            a[j, i] = cap[j, i]
    if not odd:
        _sweep_x(m1, m2, a, U, dt, kind, rho, phi, g, g1, nrow)
        _sweep_y(m1, m2, a, W, dt, kind, rho, phi, g, g1, out, krow, nrow)
    else:
        _sweep_y(m1, m2, a, W, dt, kind, rho, phi, g, g1, out, krow, nrow)
        _sweep_x(m1, m2, a, U, dt, kind, rho, phi, g, g1, nrow)
    bounds_after_sweep(m1, m2, lim, scratch)


@njit(cache=True, inline="always")
def _slide_face_rings(m1, m2, cap, dr, area, tan_repose, tol, h, i, lim):
    """:func:`_slide_face` on rings of areas ``area``: the volume that brings face i to the
    repose slope is ``excess / (1/A_donor + 1/A_receiver)``."""
    diff = h[i] - h[i - 1]
    excess = abs(diff) - dr * tan_repose
    if excess <= tol:
        return False
    donor, receiver = (i, i - 1) if diff > 0.0 else (i - 1, i)
    r1, r2 = _pull_top(m1, m2, donor, excess / (1.0 / area[donor] + 1.0 / area[receiver]),
                       lim)
    rest = _push_top(m1, m2, cap, receiver, r1, r2, lim)
    moved = r1 + r2 - rest
    if rest > 0.0:
        fr = rest / (r1 + r2)
        _push_top(m1, m2, cap, donor, r1 * fr, r2 * fr, lim)
    h[donor] -= moved / area[donor]
    h[receiver] += moved / area[receiver]
    return moved > 0.0


@njit(cache=True)
def slide_rings(m1, m2, cap, dr, area, tan_repose, tol, max_passes, h, lim):
    """:func:`slide` of a cylinder's rings: ``h_i = sum_j (m_1 + m_2)_{ji} / A_i``."""
    nx = m1.shape[1]
    column_sums(m1, m2, lim[0], h)
    for i in range(nx):
        h[i] = h[i] / area[i]
    passes = 0
    while passes < max_passes:
        moved = False
        if passes % 2 == 0:
            for i in range(1, nx):
                moved |= _slide_face_rings(m1, m2, cap, dr, area, tan_repose, tol, h, i, lim)
        else:
            for i in range(nx - 1, 0, -1):
                moved |= _slide_face_rings(m1, m2, cap, dr, area, tan_repose, tol, h, i, lim)
        passes += 1
        if not moved:
            break
    return passes
