"""The cylindrical silo's config: ``[cylinder]``, its ``[feed]`` (Q1, Q2), resolve, plan, estimate, build.

Lengths in grain sizes, the feed in ``v d^2`` (volume per unit time), times in
``1/gamma``.  The floor file is read with ``x/L = (r_w - r) / (r_w - r_s)``
(wall at x = 0, spout at x = L as in the 2-D cell).  The estimate's step is
:func:`fipy_granular.numerics.stepping.estimate_dt_rings`, the model's rule.
"""

import math

import numpy as np

from ...config.base import (DURATION, FEED3D, HEIGHT, LENGTH, MIN_FEED3D, ROWS,
                             RISE, SLOPE_CELLS, SURFACE_LAYER, check_memory, column_sizes,
                             columns_lead)
from ...config.floors import floor_points, geometry_floor, geometry_source
from ...config.flow import (FLOW, cell_state_names, check_flow, check_step_limit,
                            flow_from_config, nominal_fastest)
from ...config.mixture import MIXTURE, mixture_from_config
from ...config.run import RUN, check_run, whole_steps
from ...errors import ConfigError, ParameterError, quote
from ...numerics.rings import ring_geometry
from ...numerics.state import default_cells, default_rows, fill_height, heap_line
from .sizes import margin
from ...numerics.stepping import estimate_dt_rings, estimate_dt_rings_flow, nominal_cos2
from ...physics.mixture import check_angle
from .output import VIEW3D_CELLS, frame_bytes, view3d_bytes

__all__ = ["SCHEMA", "OPTIONAL", "resolve", "plan", "estimate", "build", "section_size"]

#: the [cylinder] keys: key -> (type, default, unit and meaning[, unit kind])
CYLINDER = {
    "radius": (float, 100.0, "grain sizes: wall radius r_w", "length"),
    "spout_radius": (float, 2.0, "grain sizes: spout radius r_s (the feed enters at r_s; "
                                 "R ~ 1/r diverges at the axis), 0 < r_s < radius", "length"),
    "nr": (int, None, "rings of [r_s, r_w], 3 or more; default 2 per grain size of the "
                      "wall radius, ceil(2 radius) (200 for radius = 100: dr <= d/2)"),
    "height": (float, None, "grain sizes: height kept as the deposit (default: enough)",
               "length"),
    "nz": (int, None, "cell rows of the deposit (default: 2 per grain size)"),
    "geometry": (str, "rectangle", "floor: a file of meshes/ read with x/L = (r_w - r) / "
                                   "(r_w - r_s) (wall at x = 0, spout at x = L as in "
                                   "the 2-D cell), so 'hopper' is a conical bottom"),
    "initial": (str, "empty", "'empty' or 'heap' (a cone at heap_angle from the wall's "
                              "foot up to the spout)"),
    "heap_angle": (float, None, "degrees: angle of the initial cone (default: mean repose)",
                   "angle"),
    "surface_layer": (float, 1.0, "grain sizes: static surface layer the exchange sees",
                      "length"),
    "small_angle": (bool, False, "true: theta = -dh/dr; false: arctan"),
}

#: the [feed] keys of a cylinder
FEED = {
    "Q1": (float, None, "v d^2 (volume per unit time): feed of species 1 through the "
                        "spout; default pi r_s (one grain layer per unit rim length)", "flow3d"),
    "Q2": (float, None, "v d^2: feed of species 2; Q1 + Q2 > 0", "flow3d"),
}

#: the sections of a cylinder config (its [run]: the silo's, without the 2-D output keys);
#: ``[flow]`` (the flow law, :data:`fipy_granular.config.flow.FLOW`) is optional: a config
#: without it has the paper's thin flow (and the hash it always had)
SCHEMA = {"mixture": MIXTURE, "cylinder": CYLINDER, "feed": FEED,
          "run": {**{k: v for k, v in RUN.items() if k not in ("output", "precision", "fields")},
                  "view3d": (bool, True, "write the 3-D cut-away silo3d.vtu at the end "
                                         f"(bounded to about {VIEW3D_CELLS} hexahedra)")},
          "flow": FLOW}
#: the sections a resolved config holds only when they were given
OPTIONAL = ("flow",)


def _shear(cfg):
    """The thick law's shear rate (units of gamma) of a config, or None (thin law)."""
    f = cfg.get("flow") or {}
    return f["shear_rate"] if f.get("law") == "thick" else None


def estimate(cfg):
    """Resources of a cylinder config before anything is allocated (as the silo's)."""
    c, r = cfg["cylinder"], cfg["run"]
    out = column_sizes(c["nr"], c["nz"], r["frames"], r["vtk"])
    out["nr"], out["nz"] = out.pop("nx"), out.pop("ny")
    # a frame: what the writer writes (output.frame_bytes, the flow law's states with it)
    frame = frame_bytes(c["nr"], c["nz"], cell_state_names(cfg))
    if r["vtk"]:
        out["disk_bytes"] += (r["frames"] + 1) * (frame - out["frame_bytes"])
    out["frame_bytes"] = frame
    p = plan(cfg)
    dr = (c["radius"] - c["spout_radius"]) / c["nr"]
    R_s = sum(p["feed"]) / (2 * math.pi * c["spout_radius"])  # rolling thickness at the spout
    m = cfg["mixture"]
    cos2 = nominal_cos2(m["theta11"], m["theta22"], c["small_angle"])
    shear = _shear(cfg)
    fastest = nominal_fastest(cfg)
    dt = (estimate_dt_rings(c["spout_radius"], dr, R_s, r, cos2, fastest) if shear is None
          else estimate_dt_rings_flow(c["spout_radius"], dr, R_s, r, cos2, shear, fastest))
    out["steps"] = whole_steps(cfg, p["duration"] / dt, "run.duration"
                               if cfg["run"]["duration"] is not None else "run.rise")
    if r["vtk"] and r.get("view3d", True):  # silo3d.vtu, uncompressed: an upper bound
        out["view3d_bytes"] = view3d_bytes(c["nr"], c["nz"])
        out["disk_bytes"] += out["view3d_bytes"]
    return out


def resolve(cfg, base_dir=None):
    """Fill the defaults of a cylinder config that depend on other keys, check every value."""
    c, f, r = cfg["cylinder"], cfg["feed"], cfg["run"]
    radius_ok = LENGTH.holds(c["radius"])
    given = {k: c[k] is not None for k in ("nr", "nz", "height")}  # named in refusals
    if c["nr"] is None:  # the default follows the radius: 2 rings per grain size
        c["nr"] = default_cells(c["radius"]) if radius_ok else 3
    # the ranges the model's constructor checks too (config/base.py: Range); None: a
    # default
    checks = [LENGTH.entry("cylinder.radius", c["radius"]),
              ("cylinder.spout_radius", 0 < c["spout_radius"] < c["radius"],
               "must lie in (0, radius) grain sizes"),
              SLOPE_CELLS.entry("cylinder.nr", c["nr"]),
              ("cylinder.nz", c["nz"] is None or ROWS.holds(c["nz"]), ROWS.text()),
              ("cylinder.height", c["height"] is None or HEIGHT.holds(c["height"]),
               HEIGHT.text()),
              SURFACE_LAYER.entry("cylinder.surface_layer", c["surface_layer"]),
              ("cylinder.initial", c["initial"] in ("empty", "heap"), "must be 'empty' or 'heap'"),
              ("feed.Q1", f["Q1"] is None or FEED3D.holds(f["Q1"]), FEED3D.text()),
              ("feed.Q2", f["Q2"] is None or FEED3D.holds(f["Q2"]), FEED3D.text()),
              RISE.entry("run.rise", r["rise"]),
              ("run.duration", r["duration"] is None or DURATION.holds(r["duration"]),
               DURATION.text())]
    check_run(cfg, checks)
    if "flow" in cfg:
        check_flow(cfg)
    if c["heap_angle"] is not None:  # the repose angles' check: degrees, not radians
        try:
            check_angle("heap_angle", c["heap_angle"])
        except ParameterError as exc:
            raise ConfigError(f"cylinder.{exc}") from None
    for key in ("Q1", "Q2"):  # default: one grain layer per unit length of the spout's rim
        f[key] = math.pi * c["spout_radius"] if f[key] is None else f[key]
    if not MIN_FEED3D.holds(f["Q1"] + f["Q2"]):
        raise ConfigError(f"feed.Q1 = {quote(f['Q1'])}: Q1 + Q2 {MIN_FEED3D.text()}")
    path, stored = geometry_source(c["geometry"], base_dir, "cylinder.geometry")
    floor_points(path, c["geometry"], "cylinder.geometry")
    c["geometry"] = stored
    p = plan(cfg, base_dir)
    if c["height"] is None:
        c["height"] = float(math.ceil(p["need"]))
    elif c["height"] < p["need"]:
        raise ConfigError(f"cylinder.height = {quote(c['height'])}: the fill needs about "
                          f"{math.ceil(p['need'])} grain sizes; raise it or lower "
                          f"{'run.duration' if r['duration'] is not None else 'run.rise'}")
    if c["nz"] is None:
        c["nz"] = default_rows(c["height"], columns=c["nr"])
    est = estimate(cfg)
    # the key the user gave that sets the larger direction; else what sets the default:
    # the radius (the rings, the cone), or the run's length for a section that a long
    # run.duration or a rise taller than the radius makes high
    tall = ("run.duration" if r["duration"] is not None else
            "run.rise" if r["rise"] > c["radius"] else "cylinder.radius")
    wide = columns_lead(c["nr"], c["nz"])  # the configs' rule: the direction with more cells
    key = next((f"cylinder.{k}" for k in (("nr",) if wide else ("nz", "height"))
                if given[k]), "cylinder.radius" if wide else tall)
    section, field = key.split(".")
    check_memory(est["memory_bytes"], key, cfg[section][field],
                 f"{c['nr']} x {c['nz']} deposit cells", error=ConfigError)
    check_step_limit(cfg, est["steps"], lambda alt: estimate(alt)["steps"], "run.rise")
    if r.get("view3d") is True:  # the default stays out of the resolved config: its hash,
        del r["view3d"]           # so the resume of a run made before the key, is unchanged


def plan(cfg, base_dir=None):
    """Derived numbers of a configured cylindrical run, in grain sizes and 1/gamma.

    ``cfg`` is resolved (every key of :data:`SCHEMA` set, a
    ``mixture`` section with the four angles in degrees).  Returns ``floor``
    (at the ring centres), ``initial``, ``feed`` ``(Q1, Q2)``, ``poured``
    (volume), ``duration``, ``need`` (height the fill needs) and ``rings``.
    """
    m, c, f, r = cfg["mixture"], cfg["cylinder"], cfg["feed"], cfg["run"]
    rw, rs, nr = c["radius"], c["spout_radius"], c["nr"]
    dr = (rw - rs) / nr
    faces, _, area = ring_geometry(rs, dr, nr)
    rc = 0.5 * (faces[1:] + faces[:-1])
    span = rw - rs
    floor = geometry_floor(c["geometry"], (rw - rc) / span, base_dir, "cylinder.geometry") * span
    mean_angle = 0.5 * (m["theta11"] + m["theta22"])
    steep = math.tan(math.radians(max(m["theta11"], m["theta22"], m["theta12"], m["theta21"])))
    cone = heap_line(floor, floor[-1], math.tan(math.radians(mean_angle)), rw - rc)
    if c["initial"] == "heap":
        ang = mean_angle if c["heap_angle"] is None else c["heap_angle"]
        initial = heap_line(floor, floor[-1], math.tan(math.radians(ang)), rw - rc)
    else:
        initial = floor
    q_default = math.pi * rs
    Q1 = q_default if f.get("Q1") is None else f["Q1"]
    Q2 = q_default if f.get("Q2") is None else f["Q2"]
    Q = Q1 + Q2
    annulus = math.pi * span * (rw + rs)
    if r.get("duration") is not None:
        duration = r["duration"]
        poured = duration * Q
    else:
        poured = float((np.maximum(cone - initial, 0.0) * area).sum()) + r["rise"] * annulus
        duration = poured / Q
    need = fill_height(initial, floor[-1], steep, rw - rc, poured, annulus, margin(Q, rs))
    return dict(floor=floor, initial=initial, feed=(Q1, Q2), poured=poured, duration=duration,
                need=need, rings=nr)


def build(cfg, base_dir=None):
    """A :class:`~.model.CylindricalSilo` from a resolved config, and the run plan (model units).

    As the silo's: returns ``(model, dict(until, grain_size, gamma))``.  Lengths of the config are in grain sizes, the
    feed in ``v d^2``, times in ``1/gamma``; ``height`` and ``nz`` default to
    what the fill needs (2 rows per grain size).
    """
    from .model import CylindricalSilo
    mix = mixture_from_config(cfg["mixture"])
    d = mix.grain_size
    c, r = cfg["cylinder"], cfg["run"]
    p = plan(cfg, base_dir)
    height, nz = section_size(cfg, p)
    flow = flow_from_config(cfg.get("flow"), d, mix.gamma, mix.v)
    model = CylindricalSilo(
        mix, c["radius"] * d, c["nr"], height * d, nz,
        feed=tuple(q * mix.v * d * d for q in p["feed"]), spout_radius=c["spout_radius"] * d,
        initial="heap" if c["initial"] == "heap" else "empty", heap_angle=c["heap_angle"],
        surface_layer=c["surface_layer"] * d, small_angle=c["small_angle"],
        floor=p["floor"] * d, backend=r["backend"], cfl=r["cfl"], gamma_dt=r["gamma_dt"],
        stepping=r["stepping"], fast_cfl=r["fast_cfl"], fast_uphill=r["fast_uphill"],
        flow=flow)
    model.view3d = bool(r.get("view3d", True))  # the geometry's final_outputs reads it
    return model, dict(until=p["duration"] / mix.gamma, grain_size=d, gamma=mix.gamma)


def section_size(cfg, p=None):
    """Height (grain sizes) and rows of the deposit section of a config: given, or enough."""
    c = cfg["cylinder"]
    if c["height"] is not None:
        height = c["height"]
    else:
        height = float(math.ceil((plan(cfg) if p is None else p)["need"]))
    nz = c["nz"] if c["nz"] is not None else default_rows(height, columns=c["nr"])
    return height, nz
