"""The step rules: one definition of each limit, used by the kernels and by every estimate.

A step of every model obeys one of two rules (docs/model.md, sections 6.4-6.6):

- **reference stepping** (the explicit scheme): the convection CFL ``v dt/dx
  <= cfl``, the exchange rates ``max(gamma, |M_aa|) dt <= gamma_dt`` and the
  uphill motion of the static surface ``gamma R dt/dx <= cfl``
  (:func:`reference_limit`);
- **fast stepping** (the exchange integrated exactly over a step): the
  outflow CFL ``v dt (outflow faces) / (cell) <= fast_cfl <= 1`` and the
  uphill limit ``gamma R cos^2(theta) dt/dx <= fast_uphill <= 1``
  (:func:`slab_fast_limit` for cells of a slab, :func:`ring_fast_limit` for
  the rings of a cylinder), a step ``1 - MARGIN`` of the limit.

The compiled kernels (:func:`stable_dt`, :func:`fast_dt`, :func:`fast_dt_rings`,
:func:`drum_limit`) read the limit's inputs off the state; the estimates of
a config (:func:`estimate_dt_slab`, :func:`estimate_dt_rings`,
:func:`estimate_dt_drum`) give the same functions the nominal inputs (the
rolling layer at the pour point, the mean repose angle), so the two cannot
drift apart.  The stepping parameters are checked here too
(:func:`check_reference`, :func:`check_stepping`), for the Python API and
the configs alike.  Also here: the status codes of the compiled loops, the
largest angle of the collision tables, :func:`land_on` (steps that land on
output times) and :func:`end_step`.
"""

import math

from .._jit import njit
from ..errors import ParameterError, check_positive, quote

__all__ = ["OK", "PAUSED", "FULL", "BROKEN", "THETA_MAX", "MARGIN", "MEAN_STEP", "land_on",
           "end_step", "reference_limit", "stable_dt", "slab_fast_limit", "fast_dt",
           "ring_fast_limit", "fast_dt_rings", "drum_limit", "nominal_cos2", "estimate_dt_slab",
           "estimate_dt_rings", "estimate_dt_drum", "check_reference", "check_stepping",
           "STEPPINGS", "MAX_STEPS", "flow_speeds", "pour_speed", "flow_fast_dt",
           "flow_stable_dt", "flow_fast_dt_rings", "estimate_dt_rings_flow", "drum_floor_speed",
           "estimate_dt_drum_flow", "drum_fast_dt", "DRUM_FAST_UPHILL", "DRUM_MEAN_STEP"]

#: status of a compiled loop: reached t_end, paused (max_steps), deposit overflowed, broken state
OK, PAUSED, FULL, BROKEN = 0, 1, 2, 3
#: the largest angle of the collision tables (radians); steeper cells read its value
THETA_MAX = 0.5 * math.pi
#: fast stepping: fraction of the outflow limit given up against round-off
MARGIN = 1e-6
#: mean step of a fill over the limit at the pour point (peaks of the surface halve some
#: steps; measured mean steps 0.66-0.91 of the limit): the estimates' factor
MEAN_STEP = 0.75
#: the most steps a model's count may hold (more is refused: an int64 with room to count on)
MAX_STEPS = 2**62
#: the steppings a model accepts
STEPPINGS = ("fast", "reference")
#: the drum's default fast_uphill, half the silo's; the drum's mean step over the limit of
#: its steady centre layer (measured 0.58-0.98), its estimates' factor (docs/model.md, 5.3)
DRUM_FAST_UPHILL, DRUM_MEAN_STEP = 0.4, 0.75
#: the reference stepping's largest cfl and gamma_dt (a peak cell feeds both faces)
REFERENCE_MAX = 0.5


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


@njit(cache=True)
def end_step(h, R1, R2, t, dt, t_end):
    """The time after a step (exactly ``t_end`` when it lands), and the first broken cell or -1.

    A cell is broken when h, R_1 or R_2 is not finite or R_a < -1e-12.
    """
    t_new = t_end if t + dt >= t_end else t + dt
    for i in range(h.shape[0]):
        if not (math.isfinite(h[i]) and R1[i] >= -1e-12 and R2[i] >= -1e-12
                and math.isfinite(R1[i]) and math.isfinite(R2[i])):
            return t_new, i
    return t_new, -1


# ------------------------------------------------------------------ reference stepping
@njit(cache=True)
def reference_limit(dx, v, gamma, cfl, gamma_dt, fastest, rmax):
    """The explicit scheme's step: ``min(cfl dx / v, gamma_dt / max(gamma, fastest), cfl dx / (gamma rmax))``.

    ``fastest`` is the largest diagonal exchange rate ``|M_aa|`` met, ``rmax``
    the thickest rolling layer (the exchange moves the surface uphill at
    speed ``gamma R``, docs/model.md, section 6.4; no limit from it when
    ``rmax`` is 0).
    """
    dt = min(cfl * dx / v, gamma_dt / max(gamma, fastest))
    if rmax > 0.0:
        dt = min(dt, cfl * dx / (gamma * rmax))
    return dt


@njit(cache=True)
def stable_dt(R1, R2, dx, v, gamma, cfl, gamma_dt, fastest=0.0):
    """:func:`reference_limit` of a state: its thickest rolling layer and fastest rate."""
    rmax = 0.0
    for i in range(R1.shape[0]):
        r = R1[i] + R2[i]
        if r > rmax:
            rmax = r
    return reference_limit(dx, v, gamma, cfl, gamma_dt, fastest, rmax)


# ------------------------------------------------------------------ fast stepping
@njit(cache=True)
def slab_fast_limit(dx, v, gamma, cfl, cfl_uphill, nout, speed):
    """The fast step of cells of width dx: ``min(cfl dx / (v nout), cfl_uphill dx / (gamma speed))``.

    ``nout`` is the most outflow faces of a cell holding grains (2 at a peak
    of the surface, else 1), ``speed`` the largest ``R cos^2(theta)`` (the
    uphill motion of the surface over gamma, upwinded: the Courant limit of
    first-order upwind advection, ``cfl_uphill <= 1``); the step is ``1 -
    MARGIN`` of the limit, so that at ``cfl = 1`` a draining cell keeps
    ``MARGIN`` of its content and round-off cannot turn it negative.
    """
    dt = cfl * dx / (v * nout)
    if speed > 0.0:
        dt = min(dt, cfl_uphill * dx / (gamma * speed))
    return dt * (1.0 - MARGIN)


@njit(cache=True, inline="always")
def _uphill_speed(r, sl, sr, small_angle):
    """``R cos^2(theta)`` of a cell (``dtheta/ds = cos^2 theta`` for theta = arctan s; R with
    ``small_angle``), theta the upwinded downhill slope ``max(sl, -sr, 0)``."""
    if small_angle:
        return r
    t = max(sl, -sr, 0.0)
    return r / (1.0 + t * t)


@njit(cache=True)
def fast_dt(h, R1, R2, dx, v, gamma, cfl, cfl_uphill, small_angle=False):
    """:func:`slab_fast_limit` of a state of the 2-D cell (faces of :func:`.kernel.update_surface`).

    A cell that holds rolling grains must not send out more than it holds:
    ``v n dt / dx <= cfl`` with n its outflow faces; the exchange moves the
    surface uphill at speed ``gamma R dtheta/ds`` (s = dh/dx; docs/model.md,
    section 6.4).  No limit from the exchange rates: the exchange is
    integrated exactly (:func:`.kernel.exact_exchange`).
    """
    return flow_fast_dt(h, R1, R2, dx, v, gamma, cfl, cfl_uphill, small_angle, False,
                        0.0, v)


# ------------------------------------------------------------------ flow laws (section 6.10)
@njit(cache=True, inline="always")
def flow_speeds(thick, v, shear, r):
    """``(mean, wave)`` speed of a rolling layer r: ``(v, v)`` for the thin law, ``(shear r /
    2, shear r)`` for the thick law (flux ``F = shear r^2 / 2``, ``dF/dr = shear r``).

    The one definition of the flow laws' speeds (docs/model.md, section 6.10): the kernels
    carry ``mean * R_a`` through a face, the step limits take the wave speed.
    """
    if thick:
        return 0.5 * shear * r, shear * r
    return v, v


def pour_speed(J, v, thick, shear):
    """The wave speed of the steady layer that carries the influx J at the pour point: v
    (thin), ``shear sqrt(2 J / shear) = sqrt(2 shear J)`` (thick).  The floor of the thick
    law's step when nothing rolls yet, and the estimates' speed."""
    if thick:
        return math.sqrt(2.0 * shear * J)
    return v


@njit(cache=True)
def flow_fast_dt(h, R1, R2, dx, v, gamma, cfl, cfl_uphill, small_angle, thick, shear,
                 floor_speed):
    """:func:`fast_dt` of a flow law: :func:`slab_fast_limit` with the largest wave speed.

    A face carries ``mean R_a`` (:func:`flow_speeds`); no cell sends out more than it holds
    when ``mean n dt/dx <= 1``, and first-order upwinding of the thick law's flux
    ``shear R^2 / 2`` is stable when its wave speed ``dF/dR = shear R = 2 mean`` obeys
    ``wave n dt/dx <= fast_cfl <= 1`` (the stricter of the two, taken).  Thin law: the wave
    speed is v, the step that of :func:`fast_dt`.  ``floor_speed`` (:func:`pour_speed`)
    bounds the speed from below, so that a silo where nothing rolls yet takes a finite step.
    The uphill limit keeps the whole R (conservative where the exchange is capped; the
    stopping term moves the surface uphill at ``gamma R dtheta/ds`` too).
    """
    n = h.shape[0]
    speed = 0.0
    nout = 1
    umax = floor_speed
    for i in range(n):
        r = R1[i] + R2[i]
        if r <= 0.0:
            continue
        sl = (h[i] - h[i - 1]) / dx if i > 0 else 0.0
        sr = (h[i + 1] - h[i]) / dx if i < n - 1 else 0.0
        if i > 0 and i < n - 1 and sl >= 0.0 and sr < 0.0:
            nout = 2
        c = _uphill_speed(r, sl, sr, small_angle)
        if c > speed:
            speed = c
        u = flow_speeds(thick, v, shear, r)[1]
        if u > umax:
            umax = u
    return slab_fast_limit(dx, umax, gamma, cfl, cfl_uphill, nout, speed)


@njit(cache=True)
def flow_stable_dt(R1, R2, dx, v, gamma, cfl, gamma_dt, fastest, thick, shear, floor_speed):
    """:func:`stable_dt` of a flow law: :func:`reference_limit` with the largest wave speed
    (at least ``floor_speed``) in place of v."""
    rmax = 0.0
    for i in range(R1.shape[0]):
        r = R1[i] + R2[i]
        if r > rmax:
            rmax = r
    umax = max(floor_speed, flow_speeds(thick, v, shear, rmax)[1])
    return reference_limit(dx, umax, gamma, cfl, gamma_dt, fastest, rmax)


@njit(cache=True)
def ring_fast_limit(dr, v, gamma, cfl, cfl_uphill, outflow, speed):
    """The fast step of rings of width dr: ``min(cfl / (v outflow), cfl_uphill dr / (gamma speed))``.

    ``outflow`` is the largest sum of a ring's outflow face areas over its
    area (1/length; a ring sending grains towards the wall loses up to
    ``2 r_{i+1/2} / (r_{i-1/2} + r_{i+1/2})`` times the 2-D cell's share),
    ``cfl dr / v`` when no ring sends anything; ``speed`` as in
    :func:`slab_fast_limit`.
    """
    dt = cfl / (v * outflow) if outflow > 0.0 else cfl * dr / v
    if speed > 0.0:
        dt = min(dt, cfl_uphill * dr / (gamma * speed))
    return dt * (1.0 - MARGIN)


@njit(cache=True)
def flow_fast_dt_rings(h, R1, R2, dr, v, gamma, cfl, cfl_uphill, face_area, area,
                       small_angle, thick, shear, floor_speed):
    """:func:`fast_dt_rings` of a flow law: :func:`ring_fast_limit` with each ring's outflow
    weighted by its wave speed (:func:`flow_speeds`, at least ``floor_speed``).

    A ring sends out ``mean sum(a_out) dt / A_i`` of its content, and first-order upwinding
    of the thick law's flux is stable for its wave speed ``shear R = 2 mean``: the limit is
    ``max_i(wave_i sum(a_out)_i / A_i) dt <= fast_cfl`` (as :func:`flow_fast_dt` in 2-D).
    Thin law: the wave speed is v everywhere and the step that of :func:`fast_dt_rings`.
    ``floor_speed`` (:func:`pour_speed` of the feed per unit length of the spout's rim)
    gives a cylinder where nothing rolls yet a finite step, ``cfl dr / floor_speed``.  The
    uphill limit as :func:`fast_dt_rings` (the whole R, conservative where the cap binds).
    """
    n = h.shape[0]
    speed = 0.0
    out_max = 0.0
    for i in range(n):
        r = R1[i] + R2[i]
        if r <= 0.0:
            continue
        out = 0.0
        if i > 0 and h[i] >= h[i - 1]:
            out += face_area[i]
        if i < n - 1 and h[i + 1] < h[i]:
            out += face_area[i + 1]
        out = max(floor_speed, flow_speeds(thick, v, shear, r)[1]) * (out / area[i])
        if out > out_max:
            out_max = out
        sl = (h[i] - h[i - 1]) / dr if i > 0 else 0.0
        sr = (h[i + 1] - h[i]) / dr if i < n - 1 else 0.0
        c = _uphill_speed(r, sl, sr, small_angle)
        if c > speed:
            speed = c
    if out_max > 0.0:  # the outflow already carries the speed: unit speed in the limit
        return ring_fast_limit(dr, 1.0, gamma, cfl, cfl_uphill, out_max, speed)
    return ring_fast_limit(dr, floor_speed, gamma, cfl, cfl_uphill, 0.0, speed)


def estimate_dt_rings_flow(spout_radius, dr, q_spout, run, cos2, shear, fastest=0.0):
    """:func:`estimate_dt_rings` of the thick law (grain units, v = gamma = 1).

    ``q_spout = Q / (2 pi r_s)`` is the flux per unit length of the spout's rim (the thin
    law's layer there): the thick layer is ``sqrt(2 q / shear)`` and its wave speed
    :func:`pour_speed`; the fast step is :data:`MEAN_STEP` of :func:`ring_fast_limit` with
    the spout ring's outflow through its outer face, as the thin law's.
    """
    R = math.sqrt(2.0 * q_spout / shear)
    u = pour_speed(q_spout, 1.0, True, shear)
    if run["stepping"] == "fast":
        rs = spout_radius
        outflow = 2.0 * (rs + dr) / (dr * (2.0 * rs + dr))
        return MEAN_STEP * ring_fast_limit(dr, u, 1.0, run["fast_cfl"], run["fast_uphill"],
                                           outflow, R * cos2)
    return reference_limit(dr, u, 1.0, run["cfl"], run["gamma_dt"], fastest, R)


@njit(cache=True)
def fast_dt_rings(h, R1, R2, dr, v, gamma, cfl, cfl_uphill, face_area, area,
                  small_angle=False):
    """:func:`ring_fast_limit` of a state of the cylinder (faces of :func:`.rings.radial_fluxes`).

    Face i takes ring i's grains towards the axis when ``h_i >= h_{i-1}``,
    face i+1 towards the wall when ``h_{i+1} < h_i``; the spout and wall
    faces are closed.
    """
    n = h.shape[0]
    speed = 0.0
    out_max = 0.0
    for i in range(n):
        r = R1[i] + R2[i]
        if r <= 0.0:
            continue
        out = 0.0
        if i > 0 and h[i] >= h[i - 1]:
            out += face_area[i]
        if i < n - 1 and h[i + 1] < h[i]:
            out += face_area[i + 1]
        out /= area[i]
        if out > out_max:
            out_max = out
        sl = (h[i] - h[i - 1]) / dr if i > 0 else 0.0
        sr = (h[i + 1] - h[i]) / dr if i < n - 1 else 0.0
        c = _uphill_speed(r, sl, sr, small_angle)
        if c > speed:
            speed = c
    return ring_fast_limit(dr, v, gamma, cfl, cfl_uphill, out_max, speed)


@njit(cache=True)
def drum_limit(dt, ds, cfl, dphi, omega, advect, e, hmax):
    """The drum's step from the reference step ``dt``: a ring's crossing moves by at most one
    sector, ``Omega dt <= dphi``; with the store advected, ``Omega (|e| + h) dt <= cfl ds``."""
    dt = min(dt, dphi / omega)
    if advect:
        dt = min(dt, cfl * ds / (omega * (abs(e) + hmax) + 1e-300))
    return dt


@njit(cache=True)
def drum_fast_dt(h, af, R1, R2, ds, v, gamma, cfl, cfl_uphill, thick, shear, floor_speed):
    """:func:`slab_fast_limit` of a drum's surface, before :func:`drum_limit` (docs/model.md,
    section 5.3): face k (angle ``af_k``) takes cell k's grains where ``af_k >= 0``, cell
    k-1's otherwise, face 0 the lowest cell's, face n none; ``nout`` the most outflow faces
    of a cell holding grains, the wave speed the largest of :func:`flow_speeds` (at least
    ``floor_speed``), the uphill speed the largest ``R / (1 + t^2)``, t the slope dh/ds of
    the face that sets ``theta = max(af_k, -af_{k+1}, 0)`` (0 where theta is 0)."""
    n = R1.shape[0]
    speed = 0.0
    nout = 1
    umax = floor_speed
    for k in range(n):
        r = R1[k] + R2[k]
        if r <= 0.0:
            continue
        nout = max(nout, (1 if (k == 0 or af[k] >= 0.0) else 0)
                   + (1 if (k < n - 1 and af[k + 1] < 0.0) else 0))
        lower, upper = af[k], -af[k + 1]
        if lower >= upper and lower > 0.0:
            t = (h[k] - h[k - 1]) / ds if k > 0 else 0.0
        else:
            t = (h[k + 1] - h[k]) / ds if (upper > 0.0 and k < n - 1) else 0.0
        speed = max(speed, r / (1.0 + t * t))
        umax = max(umax, flow_speeds(thick, v, shear, r)[1])
    return slab_fast_limit(ds, umax, gamma, cfl, cfl_uphill, nout, speed)


def drum_floor_speed(omega, half_chord, v, thick, shear):
    """The least wave speed of a drum's step with a flow law: that of the steady layer at the
    centre of the surface, which carries ``q = Omega c^2 / 2`` (:func:`pour_speed` of q: v
    for the thin law, ``sqrt(2 shear q) = c sqrt(shear Omega)`` for the thick law;
    docs/model.md, section 6.10, "The drum")."""
    return pour_speed(0.5 * omega * half_chord ** 2, v, thick, shear)


def estimate_dt_drum_flow(ds, omega, half_chord, n_phi, run, shear):
    """:func:`estimate_dt_drum` of the thick law: the centre layer ``sqrt(Omega c^2 / shear)``
    at the wave speed :func:`drum_floor_speed` (grain units, shear in units of gamma)."""
    R = math.sqrt(omega * half_chord ** 2 / shear)
    u = drum_floor_speed(omega, half_chord, 1.0, True, shear)
    return _drum_estimate(ds, u, R, omega, n_phi, run)


def _drum_estimate(ds, u, R, omega, n_phi, run):
    """:data:`DRUM_MEAN_STEP` of the drum's step at the layer R and wave speed u (a config's
    ``[run]``; no ``stepping``: the reference one)."""
    if run.get("stepping", "reference") == "fast":
        cfl = run["fast_cfl"]
        dt = slab_fast_limit(ds, u, 1.0, cfl, run["fast_uphill"], 1, R)
    else:
        cfl = run["cfl"]
        dt = reference_limit(ds, u, 1.0, cfl, run["gamma_dt"], 0.0, R)
    return drum_limit(DRUM_MEAN_STEP * dt, ds, cfl, 2.0 * math.pi / n_phi, omega, False,
                      0.0, 0.0)


# ------------------------------------------------------------------ estimates (grain units)
def nominal_cos2(theta11, theta22, small_angle):
    """``cos^2`` of the mean pure repose angle (degrees in), 1 with ``small_angle``: the
    uphill factor of the estimates."""
    if small_angle:
        return 1.0
    return math.cos(math.radians(0.5 * (theta11 + theta22))) ** 2


def estimate_dt_slab(dx, J, run, cos2, shear=None, fastest=0.0):
    """The mean step of a 2-D fill (grain units, v = gamma = 1) with the rolling layer ``R = J``.

    ``run`` holds ``stepping``, ``cfl``, ``gamma_dt``, ``fast_cfl`` and
    ``fast_uphill`` (a config's ``[run]``); the fast step is
    :data:`MEAN_STEP` of :func:`slab_fast_limit` at one outflow face.  With
    ``shear`` (the thick law's shear rate, units of gamma) the pour point's
    layer is ``sqrt(2 J / shear)`` and its wave speed :func:`pour_speed`.  ``fastest``
    (also of :func:`estimate_dt_rings` and :func:`estimate_dt_rings_flow`): the largest
    diagonal rate of the reference step, :func:`reference_limit`'s; 0 (rates below gamma)
    for the paper's law, the stopping rate added with a stopping angle (the configs'
    ``nominal_fastest``).
    """
    if shear is not None:
        R = math.sqrt(2.0 * J / shear)
        u = pour_speed(J, 1.0, True, shear)
        if run["stepping"] == "fast":
            return MEAN_STEP * slab_fast_limit(dx, u, 1.0, run["fast_cfl"], run["fast_uphill"],
                                               1, R * cos2)
        return reference_limit(dx, u, 1.0, run["cfl"], run["gamma_dt"], fastest, R)
    if run["stepping"] == "fast":
        return MEAN_STEP * slab_fast_limit(dx, 1.0, 1.0, run["fast_cfl"], run["fast_uphill"],
                                           1, J * cos2)
    return reference_limit(dx, 1.0, 1.0, run["cfl"], run["gamma_dt"], fastest, J)


def estimate_dt_rings(spout_radius, dr, R_spout, run, cos2, fastest=0.0):
    """The mean step of a cylindrical fill (grain units) with ``R_spout`` at the spout ring.

    The fast step is :data:`MEAN_STEP` of :func:`ring_fast_limit` with the
    spout ring's outflow through its outer face.
    """
    if run["stepping"] == "fast":
        rs = spout_radius
        outflow = 2.0 * (rs + dr) / (dr * (2.0 * rs + dr))  # face area over ring area
        return MEAN_STEP * ring_fast_limit(dr, 1.0, 1.0, run["fast_cfl"], run["fast_uphill"],
                                           outflow, R_spout * cos2)
    return reference_limit(dr, 1.0, 1.0, run["cfl"], run["gamma_dt"], fastest, R_spout)


def estimate_dt_drum(ds, omega, half_chord, n_phi, run):
    """The mean step of a drum (grain units) at the steady thin flow's thickest layer
    ``Omega c^2 / 2`` (docs/model.md, section 5.3), in the run's stepping."""
    return _drum_estimate(ds, 1.0, 0.5 * omega * half_chord ** 2, omega, n_phi, run)


# ------------------------------------------------------------------ parameter checks
def check_reference(cfl, gamma_dt):
    """``(cfl, gamma_dt)`` of the reference stepping; one-line ParameterError.

    Each in (0, 0.5], and ``2 cfl + gamma_dt <= 1``: the explicit step keeps
    ``R (1 - n cfl - rate dt)`` of a cell with n <= 2 outflow faces, so R stays
    non-negative (docs/model.md, section 6.5) wherever the parameters are
    accepted.
    """
    cfl = check_positive("cfl", cfl)
    if cfl > REFERENCE_MAX:
        raise ParameterError(f"cfl = {quote(cfl)}: must be <= {REFERENCE_MAX:g} (a peak cell "
                             "feeds both faces)")
    gamma_dt = check_positive("gamma_dt", gamma_dt)
    if gamma_dt > REFERENCE_MAX:
        raise ParameterError(f"gamma_dt = {quote(gamma_dt)}: must be <= {REFERENCE_MAX:g}")
    if 2.0 * cfl + gamma_dt > 1.0:
        # a cell feeding both faces (2 cfl of its R) while the exchange takes gamma_dt of it
        # keeps 1 - 2 cfl - gamma_dt: below zero the explicit step can turn R negative
        # (met: the silo at cfl = 0.5, gamma_dt >= 0.25; the drum at 0.4 and 0.4)
        name, value = ("cfl", cfl) if 2.0 * cfl >= gamma_dt else ("gamma_dt", gamma_dt)
        raise ParameterError(f"{name} = {quote(value)}: 2 cfl + gamma_dt = "
                             f"{2.0 * cfl + gamma_dt:.3g} (cfl = {cfl:g}, gamma_dt = "
                             f"{gamma_dt:g}) must be <= 1, or a cell that feeds both faces "
                             "while the exchange captures can turn negative")
    return cfl, gamma_dt


def check_stepping(stepping, fast_cfl, fast_uphill):
    """``(stepping, fast_cfl, fast_uphill)`` checked (the silo's and the cylinder's).

    ``stepping`` is "fast" or "reference"; both limits of the fast stepping
    lie in (0, 1]: a cell cannot send out more than it holds, and the
    surface's uphill motion is upwinded.  One-line :class:`ParameterError`.
    """
    if stepping not in STEPPINGS:
        raise ParameterError(f"stepping = {quote(stepping)}: must be 'fast' or 'reference'")
    fast_cfl = check_positive("fast_cfl", fast_cfl)
    if fast_cfl > 1.0:
        raise ParameterError(f"fast_cfl = {quote(fast_cfl)}: must be <= 1 (a cell cannot "
                             "send out more than it holds)")
    fast_uphill = check_positive("fast_uphill", fast_uphill)
    if fast_uphill > 1.0:
        raise ParameterError(f"fast_uphill = {quote(fast_uphill)}: must be <= 1 (upwind "
                             "motion of the surface)")
    return stepping, fast_cfl, fast_uphill
