"""The discharge's config: ``[discharge]`` (the fill, the outlet, the flow), its ``[run]``.

Lengths in grain sizes ``d``, the rate in ``v d`` (volume per unit
thickness and time), times in ``1/gamma``, as the fill's.  The ``[mixture]``
is the fill's: :func:`resolve` is given the fill
(:func:`~.fill.read_fill`, which :class:`~.geometry.DischargeGeometry`
reads) and copies its resolved ``[mixture]`` over whatever the config gave.
:func:`plan` gives the rate (Beverloo's law unless given), the fill's
volume and the end time; :func:`estimate` the resources; :func:`build`
the :class:`~.model.Discharge`.
"""

import copy

from ...config.base import LIMITS, available_memory, check_all, column_sizes, gb
from ...config.mixture import MIXTURE
from ...config.run import COORDINATES, run_keys, whole_steps
from ...errors import ConfigError, ParameterError, quote
from .axisymmetric import BEVERLOO_C_3D, beverloo_rate_3d
from .kinematic import (BEVERLOO_C, BEVERLOO_K, KINEMATIC_B, beverloo_rate, bottom_rows,
                        conservative_fluxes)

__all__ = ["SCHEMA", "DISCHARGE", "resolve", "plan", "estimate", "build", "surface_options",
           "RECORDS"]

#: rows of the outlet record besides the start (the model's RECORDS)
RECORDS = 400

#: the [discharge] keys: key -> (type, default, unit and meaning[, unit kind])
DISCHARGE = {
    "fill": (str, None, "the output directory of a finished fill of a 2-D silo or of a "
                        "cylinder (flat floor), relative "
                        "to the config file; its deposit and [mixture] are used, nothing is "
                        "written there"),
    "fill_state": (str, None, "recorded when the discharge is configured: the fill's config "
                              "hash and final step (the discharge's output keeps that fill in "
                              "fill.npz; without it, a fill changed since is refused)"),
    "outlet_width": (float, 10.0, "grain sizes: width D of the outlet in the floor, in "
                                  "(beverloo_k, L]", "length"),
    "outlet_radius": (float, None, "grain sizes: radius R_0 of a cylinder's outlet, on its "
                                   "axis (default outlet_width / 2; a cylindrical fill only)",
                      "length"),
    "outlet_x": (float, None, "grain sizes: centre of the outlet (default: the middle of the "
                              "floor); the outlet must lie on the floor", "length"),
    "kinematic_b": (float, KINEMATIC_B, "grain sizes: B of the kinematic model dv/dz = B "
                                        "d^2v/dx^2 (Nedderman and Tuzun 1979), > 0", "length"),
    "rate": (float, None, "v d: discharge rate Q (bulk volume per unit thickness and time; "
                          "a cylinder's in v d^2, volume per time, grain units only); "
                          "default Beverloo's law", "flow2d"),
    "beverloo_c": (float, None, f"Beverloo's coefficient C, > 0: Q = C sqrt(g) (D - k d)^(3/2) "
                                f"of a slot (default {BEVERLOO_C:g}), Q = C sqrt(g) "
                                f"(2 R_0 - k d)^(5/2) of a circular outlet (default "
                                f"{BEVERLOO_C_3D:g})"),
    "surface_flow": (bool, None, "true (the default): where the free surface is steeper than "
                                 "the mixture's steepest repose angle, grains roll down it "
                                 "with the fill's surface flow (exchange, segregation; on a "
                                 "cylinder's rings too); false: they slide at the mean repose "
                                 "angle keeping their composition"),
    "beverloo_k": (float, None, f"Beverloo's k (in grain sizes d: the empty annulus k d), "
                                f">= 0 (default {BEVERLOO_K:g}); with a given rate, an outlet "
                                f"must still be wider than {BEVERLOO_K:g} d"),
}

#: the keys of Beverloo's law: a given ``rate`` leaves them out (the rate is given or the law's)
BEVERLOO_KEYS = ("beverloo_c", "beverloo_k")

#: the [run] keys of a discharge
DISCHARGE_RUN = run_keys(
    "duration", "frames", "vtk", "coordinates", "pictures", "checkpoint_seconds",
    duration=(float, None, "1/gamma: simulated time to discharge (overrides fraction), "
                           f"<= {LIMITS['duration']:g}", "time"),
    vtk=(bool, True, "write the ParaView series and outlet.csv at each frame"),
    pictures=(bool, True, "write discharge.png at the end (and outlet.csv without vtk)"))
DISCHARGE_RUN["fraction"] = (float, 0.99, "end when this fraction of the fill has left at "
                                          "the constant rate Q (t = fraction V / Q), in "
                                          "(0, 1]")
DISCHARGE_RUN["cfl"] = (float, 0.4, "share of a cell's volume moved in a step, in (0, 0.5]")

#: the [mixture] of a discharge: the fill's, copied by resolve
MIXTURE_OF_FILL = {k: (e[0], e[1], "the fill's (copied from its config.toml): " + e[2], *e[3:])
                   for k, e in MIXTURE.items()}

#: the sections of a discharge config
SCHEMA = {"mixture": MIXTURE_OF_FILL, "discharge": DISCHARGE, "run": DISCHARGE_RUN}


def is_combined(raw):
    """Whether a config (raw or resolved) is a fill's with a ``[discharge]`` to follow it: its
    ``[discharge]`` names no ``fill`` (docs/model.md, section 5.4)."""
    c = raw.get("discharge") if isinstance(raw, dict) else None
    return isinstance(c, dict) and "fill" not in c


#: the [discharge] of a fill's config (the discharge follows the fill): no fill to name; the
#: end and the step of the discharge (its [run] is the fill's)
FOLLOWING = {k: e for k, e in DISCHARGE.items() if k not in ("fill", "fill_state")}
FOLLOWING["fraction"] = DISCHARGE_RUN["fraction"]
FOLLOWING["cfl"] = DISCHARGE_RUN["cfl"]


def run_keys_of(cfg):
    """The discharge's run keys: ``duration, fraction, cfl, frames, checkpoint_seconds`` (its
    ``[run]``, or for a discharge that follows its fill the [discharge]'s end and step and the
    fill's frames; no duration)."""
    if not is_combined(cfg):
        return cfg["run"]
    c, r = cfg["discharge"], cfg["run"]
    return dict(duration=None, fraction=c["fraction"], cfl=c["cfl"], frames=r["frames"],
                checkpoint_seconds=r["checkpoint_seconds"])


def resolve(cfg, fill):
    """Check every value of a discharge config against its ``fill`` (:class:`~.fill.Fill`).

    The fill's ``[mixture]`` replaces the config's.  Refused (one line naming
    the key): an outlet no wider than ``k d`` or wider than the silo, an
    outlet off the floor, ``kinematic_b <= 0``, a rate, fraction, duration or
    cfl out of range, a run of too many steps or too much memory.
    """
    c, r = cfg["discharge"], run_keys_of(cfg)
    combined = is_combined(cfg)
    if combined:
        pass  # the fill is this config's own: its [mixture] and [run] are checked already
    elif c["fill_state"] is None:
        c["fill_state"] = fill.fingerprint
    elif c["fill_state"] != fill.fingerprint:
        raise ConfigError(f"discharge.fill = {quote(c['fill'])}: that fill has changed since this "
                          "discharge began (re-run or overwritten); the discharge's output "
                          "keeps it as it was (fill.npz): a --resume without options goes on "
                          "from that copy; to discharge the fill as it is now, start anew "
                          "(--overwrite, or another output directory)")
    if not combined:
        cfg["mixture"] = copy.deepcopy(fill.cfg["mixture"])
    rk = "discharge" if combined else "run"
    L = fill.length / fill.grain_size
    lim = LIMITS
    ring = getattr(fill, "axisymmetric", False)
    given = [k for k in BEVERLOO_KEYS if c[k] is not None]
    if c["rate"] is not None and given:
        raise ConfigError(f"discharge.rate = {quote(c['rate'])} and discharge.{given[0]} = "
                          f"{quote(c[given[0]])}: the rate is either given or Beverloo's law's; "
                          f"leave out one of them")
    if c["rate"] is None:  # Beverloo's law: its keys' defaults (a given rate has none)
        if c["beverloo_c"] is None:
            c["beverloo_c"] = BEVERLOO_C_3D if ring else BEVERLOO_C
        if c["beverloo_k"] is None:
            c["beverloo_k"] = BEVERLOO_K
    k = BEVERLOO_K if c["beverloo_k"] is None else c["beverloo_k"]
    if c["surface_flow"] is None:
        c["surface_flow"] = True
    if ring:
        _check_cylinder(cfg, c, L, k)
    elif c["outlet_radius"] is not None:
        raise ConfigError(f"discharge.outlet_radius = {quote(c['outlet_radius'])}: a "
                          "cylinder's key; a 2-D silo's outlet has outlet_width")
    check_all(cfg, [
        ("discharge.kinematic_b", 0 < c["kinematic_b"] <= lim["length"],
         f"must lie in (0, {lim['length']:g}] grain sizes"),
        ("discharge.beverloo_c", c["beverloo_c"] is None or 0 < c["beverloo_c"] <= 100,
         "must lie in (0, 100]"),
        ("discharge.beverloo_k", 0 <= k <= 100, "must lie in [0, 100]"),
        ("discharge.outlet_width", ring or c["outlet_width"] <= L,
         f"an outlet wider than the silo (L = {L:g} grain sizes)"),
        ("discharge.outlet_width", ring or c["outlet_width"] > k,
         f"must exceed beverloo_k = {k:g} grain sizes (Beverloo's law: no flow, "
         "the outlet jams)"),
        ("discharge.rate", c["rate"] is None or 0 < c["rate"] <= lim["influx"] * 1e3,
         f"must lie in (0, {lim['influx'] * 1e3:g}] v d"),
        ("run.frames", 1 <= r["frames"] <= lim["frames"], f"must lie in [1, {lim['frames']}]"),
        ("run.checkpoint_seconds", 0 <= r["checkpoint_seconds"] <= lim["checkpoint_seconds"],
         f"must lie in [0, {lim['checkpoint_seconds']:g}]"),
        ("run.duration", r["duration"] is None or 0 < r["duration"] <= lim["duration"],
         f"must lie in (0, {lim['duration']:g}] (1/gamma)"),
        (f"{rk}.fraction", 0 < r["fraction"] <= 1, "must lie in (0, 1]"),
        (f"{rk}.cfl", 0 < r["cfl"] <= 0.5, "must lie in (0, 0.5]")])
    if not combined:  # the series' points (the fill's [units] for metres: config.api checks)
        check_all(cfg, [("run.coordinates", cfg["run"].get("coordinates") in
                         (None,) + COORDINATES, "must be 'grains' or 'physical'")])
        if cfg["run"].get("coordinates", "grains") in (None, "grains"):
            cfg["run"].pop("coordinates", None)  # the default stays out: the hash is as before
    if c["outlet_x"] is not None:
        lo, hi = c["outlet_x"] - c["outlet_width"] / 2, c["outlet_x"] + c["outlet_width"] / 2
        if lo < 0 or hi > L * (1 + 1e-12):
            raise ConfigError(f"discharge.outlet_x = {quote(c['outlet_x'])}: an outlet off the "
                              f"floor ([{lo:g}, {hi:g}] is not within [0, {L:g}] grain sizes "
                              f"for outlet_width = {c['outlet_width']:g})")
    est = estimate(cfg, fill)
    avail = available_memory()
    if avail is not None and est["memory_bytes"] > avail:
        raise ConfigError(f"discharge.fill = {quote(c['fill'])}: {fill.nx} x {fill.ny} cells "
                          f"need about {gb(est['memory_bytes'])} of memory, this machine has "
                          f"{gb(avail)} available")
    if est["steps"] > lim["steps"]:
        key = "run.duration" if r["duration"] is not None else f"{rk}.fraction"
        raise ConfigError(f"{key} = {quote(r[key.split('.')[1]])}: about {est['steps']:.3g} "
                          f"time steps, more than {lim['steps']:g} (a wider outlet, a larger "
                          f"rate (discharge.rate or the Beverloo keys; now "
                          f"{plan(cfg, fill)['rate']:.3g} v d) or a larger cfl takes fewer)")


def _check_cylinder(cfg, c, radius, k):
    """The outlet of a cylinder's discharge: on its axis, of radius ``R_0`` in
    ``(k d / 2, r_w]``."""
    if c["outlet_radius"] is None:
        c["outlet_radius"] = 0.5 * c["outlet_width"]
    r0 = c["outlet_radius"]
    if c["outlet_x"] is not None:
        raise ConfigError(f"discharge.outlet_x = {quote(c['outlet_x'])}: a cylinder's outlet is "
                          "on its axis")
    if not 0 < r0 <= radius * (1 + 1e-12):
        raise ConfigError(f"discharge.outlet_radius = {quote(r0)}: must lie in (0, {radius:g}] "
                          "grain sizes (an outlet wider than the cylinder)")
    if not 2 * r0 > k:
        raise ConfigError(f"discharge.outlet_radius = {quote(r0)}: the diameter must exceed "
                          f"beverloo_k = {k:g} grain sizes (Beverloo's law: no "
                          "flow, the outlet jams)")


def plan(cfg, fill):
    """Derived numbers of a discharge, in grain units: ``rate`` (Q, v d), ``volume`` (the
    fill's, d^2), ``until`` (1/gamma), ``outlet_x`` (d), ``length`` (d), ``flow``."""
    c, r = cfg["discharge"], run_keys_of(cfg)
    d = fill.grain_size
    L = fill.length / d
    ring = getattr(fill, "axisymmetric", False)
    if c["rate"] is not None:
        rate = c["rate"]
    else:
        try:
            rate = (beverloo_rate_3d(c["outlet_radius"], 1.0, c["beverloo_c"], c["beverloo_k"],
                                     fill.gravity) if ring else
                    beverloo_rate(c["outlet_width"], 1.0, c["beverloo_c"], c["beverloo_k"],
                                  fill.gravity))
        except ParameterError as exc:
            raise ConfigError(f"discharge.{exc}") from None
    volume = fill.total_volume / d ** (3 if ring else 2)
    until = r["duration"] if r["duration"] is not None else r["fraction"] * volume / rate
    x0 = L / 2 if c["outlet_x"] is None else c["outlet_x"]
    if c["outlet_x"] is None and not getattr(fill, "flat", True):
        # a floor that is not flat: the outlet at its lowest point, kept on the floor
        import numpy as np
        x = (np.arange(fill.nx) + 0.5) * fill.dx / d
        low = x[fill.floor <= fill.floor.min() + 1e-12 * max(fill.height, 1.0)]
        half = 0.5 * c["outlet_width"]
        x0 = float(min(max(0.5 * (low.min() + low.max()), half), L - half))
    if ring:
        x0 = 0.0
        flow = "plug" if c["outlet_radius"] >= L * (1 - 1e-12) else "funnel"
    elif not getattr(fill, "flat", True):
        flow = "mass or funnel (the field decides)"
    else:
        flow = "plug" if c["outlet_width"] >= L * (1 - 1e-12) else "funnel"
    return dict(rate=rate, volume=volume, until=until, outlet_x=x0, length=L, flow=flow)


def estimate(cfg, fill):
    """Resources of a discharge before anything is allocated (as the silo's estimate).

    The step is the model's rule (:func:`~.kernels.stable_dt`, written here
    in numpy) on the lowest rows of its field (:func:`~.kinematic.bottom_rows`:
    the fastest cells are next to the outlet).
    """
    import numpy as np
    c, r = cfg["discharge"], run_keys_of(cfg)
    p = plan(cfg, fill)
    d = fill.grain_size
    dx, dy = fill.dx / d, fill.dy / d
    out = column_sizes(fill.nx, fill.ny, r["frames"], cfg["run"]["vtk"])
    rows = min(fill.ny, 24)
    if getattr(fill, "axisymmetric", False):  # the rings' field (FiPy), their volumes
        from .axisymmetric import cylindrical_field, ring_areas
        f = cylindrical_field(fill.nx, dx, rows, dy, c["kinematic_b"], c["outlet_radius"],
                              p["rate"])
        W, U, vol = f.W, f.U, ring_areas(fill.nx, dx)[None, :] * dy
    else:
        v = bottom_rows(fill.nx, dx, rows, dy, c["kinematic_b"], p["outlet_x"],
                        c["outlet_width"], p["rate"])
        W, U = conservative_fluxes(v, dx, v[0] * dx)
        vol = dx * dy
    U_in = np.maximum(U[:, :-1], 0) + np.maximum(-U[:, 1:], 0)
    U_out = np.maximum(-U[:, :-1], 0) + np.maximum(U[:, 1:], 0)
    W_in = np.maximum(W[1:], 0) + np.maximum(-W[:-1], 0)
    W_out = np.maximum(W[:-1], 0) + np.maximum(-W[1:], 0)
    per_cell = float(np.max(np.maximum(np.maximum(U_in, U_out),
                                       np.maximum(W_in, W_out)) / vol))
    out["steps"] = _whole_steps(cfg, p["until"] * per_cell / r["cfl"])
    if c["surface_flow"]:  # the surface flow's step (surface.surface_dt) where grains roll:
        # its outflow limit (one outflow face). The advection's steps do not grow at a low
        # rate, the surface flow's do (as 1/Q); measured 0.7-1.2 of the steps taken
        from ...numerics.stepping import slab_fast_limit
        from .surface import FAST_CFL, FAST_UPHILL
        dt = slab_fast_limit(dx, fill.v / (fill.gamma * d), 1.0, FAST_CFL, FAST_UPHILL, 1, 0.0)
        out["steps"] = max(out["steps"], _whole_steps(cfg, p["until"] / dt))
    out["checkpoint_bytes"] = (2 * 8 * fill.nx * fill.ny + 2 * 8 * fill.nx
                               + 4 * 8 * (RECORDS + 1) + 4096)
    if not is_combined(cfg):  # its own copy of its fill (fill.npz: two volumes, the floor)
        out["disk_bytes"] += 2 * 8 * fill.nx * fill.ny + 2 * 8 * fill.nx + 2**16
    return out


def surface_options(c, fill):
    """The model's keywords of the free surface (the fill's mixture, surface layer and angle
    option with ``surface_flow``; the slides at the mean repose angle without), of a
    cylinder, and of a floor that is not flat (its rows)."""
    floor = {} if getattr(fill, "flat", True) else dict(floor_rows=fill.floor_rows)
    if getattr(fill, "axisymmetric", False):
        floor = dict(axisymmetric=True)
    if c["surface_flow"]:
        return dict(mixture=fill.mixture, surface_layer=fill.surface_layer,
                    small_angle=fill.small_angle, **floor)
    return dict(repose_angle=fill.repose_angle, **floor)


def build(cfg, fill, start=0.0):
    """A :class:`~.model.Discharge` of a resolved config and its fill, and the run plan:
    ``(model, dict(until, grain_size, gamma))`` in model units (the discharge starts at
    ``start``: a discharge that follows its fill starts at the fill's end)."""
    from .model import Discharge
    c, r = cfg["discharge"], run_keys_of(cfg)
    p = plan(cfg, fill)
    d, v, gamma = fill.grain_size, fill.v, fill.gamma
    width = 2 * c["outlet_radius"] if getattr(fill, "axisymmetric", False) else \
        c["outlet_width"]
    model = Discharge(fill.volume1, fill.volume2, fill.dx, fill.dy,
                      outlet_width=width * d,
                      rate=p["rate"] * v * d ** (2 if getattr(fill, "axisymmetric", False)
                                                 else 1),
                      kinematic_b=c["kinematic_b"] * d, until=start + p["until"] / gamma,
                      outlet_x=p["outlet_x"] * d, cfl=r["cfl"], records=RECORDS,
                      grain_size=d, gamma=gamma, start=start, **surface_options(c, fill))
    return model, dict(until=start + p["until"] / gamma, grain_size=d, gamma=gamma)


def _whole_steps(cfg, steps):
    """``ceil(steps)``, or the configs' one-line refusal of an infinite estimate (a rate so
    small, ``rate = 1e-320``, that the discharge would never end: an OverflowError before)
    naming the key that sets its length (:func:`~fipy_granular.config.run.whole_steps`)."""
    c, r = cfg["discharge"], cfg["run"]
    return whole_steps(cfg, steps, "run.duration" if r.get("duration") is not None else
                       "discharge.rate" if c.get("rate") is not None else "run.fraction")
