"""The 2-D silo's config: its sections, how they resolve, what a run of them costs, the build.

``[silo]`` (the cell: width, cells, floor, start), ``[feed]`` (the influx at
the pour point, constant or a schedule of :mod:`fipy_granular.physics.feed`)
and ``[run]`` (:data:`fipy_granular.config.run.RUN`, all of it).  Lengths in
grain sizes ``d = v / gamma`` (eq. gamma), times in ``1 / gamma``, influxes in
``v d``.  :func:`resolve` fills the defaults that depend on other keys and
checks every value and size before anything is allocated; :func:`plan` gives
the derived numbers of a run (floor, heap area, duration, height);
:func:`estimate` its resources, with the step of
:func:`fipy_granular.numerics.stepping.estimate_dt_slab` (the model's own
rule); :func:`build` the :class:`~.model.Silo`.
"""

import math

from ...config.base import (DURATION, HEIGHT, INFLUX, LENGTH, LIMITS, MIN_INFLUX, ROWS,
                             RISE, SLOPE_CELLS, SURFACE_LAYER, check_memory, column_sizes,
                             columns_lead)
from ...config.floors import floor_points, geometry_floor, geometry_source
from ...config.mixture import MIXTURE, mixture_from_config
from ...config.flow import (FLOW, cell_state_names, check_flow, flow_from_config,
                            nominal_fastest, shear_blame)
from ...config.run import RUN, check_run
from ...errors import ConfigError, ParameterError, quote
from ...numerics.state import (area_to_heap, default_cells, default_rows, fill_height,
                               heap_line)
from ...numerics.stepping import estimate_dt_slab, nominal_cos2
from ...physics.mixture import check_angle
from .output import frame_bytes, frame_defaults

__all__ = ["SCHEMA", "resolve", "plan", "estimate", "build", "feed_schedule", "peak_feed",
           "FEED_KEYS", "fill_time"]

#: the [silo] keys: key -> (type, default, unit and meaning[, unit kind])
SILO = {
    "length": (float, 100.0, f"grain sizes: width L (1 to {LIMITS['length']:g}), grains "
                             "poured at x = L", "length"),
    "nx": (int, None, f"cells along the slope, 3 to {LIMITS['cells_1d']:g} (and the deposit "
                      "must fit in memory); default 2 per grain size, ceil(2 L) (200 for "
                      "L = 100; the convergence table in README, 'Grid')"),
    "height": (float, None, "grain sizes: height kept as the deposit (default: enough)",
               "length"),
    "ny": (int, None, "cell rows of the deposit (default: 2 per grain size), "
                      f"<= {LIMITS['cells_1d']:g}"),
    "geometry": (str, "rectangle", "silo floor: a file of meshes/ (rectangle, inclined, "
                                   "hopper) or a path to one (relative to the config "
                                   f"file, <= {LIMITS['geometry_bytes'] >> 10} KiB)"),
    "initial": (str, "empty", "'empty' or 'heap' (a heap at heap_angle from the wall's foot)"),
    "heap_angle": (float, None, "degrees: angle of the initial heap (default: mean repose)",
                   "angle"),
    "surface_layer": (float, 1.0, "grain sizes: static surface layer the exchange sees, "
                                  f"<= {LIMITS['surface_layer']:g}", "length"),
    "small_angle": (bool, False, "true: theta = dh/dx as in the paper; false: arctan"),
    "surface_renewal": (str, None, "how the surface layer is renewed: 'mixed' (default: "
                                   "stirred through its thickness) or 'stacked' (the top "
                                   "surface_layer of the deposit as laid); docs/model.md "
                                   "section 6.11"),
}

#: the [feed] keys
FEED = {
    "J1": (float, 0.5, f"v d: influx of species 1 at the pour point, <= {LIMITS['influx']:g}",
           "flow2d"),
    "J2": (float, 0.5, f"v d: influx of species 2 at the pour point, <= {LIMITS['influx']:g}; "
                       f"J1 + J2 >= {LIMITS['min_influx']:g}", "flow2d"),
    "kind": (str, "constant", "the feed in time: 'constant' (J1, J2), 'square' (J1, J2 "
                              "for a fraction duty of each period, low times them "
                              "otherwise), 'sine' (J (1 + amplitude sin(2 pi (t/period "
                              "+ phase)))) or 'table' (times, J1s, J2s)"),
    "period": (float, None, "1/gamma: period of a square or sine feed", "time"),
    "duty": (float, None, "square feed: high fraction of each period, in (0, 1] "
                          "(default 0.5)"),
    "low": (float, None, "square feed: the low feed as a factor of J1, J2, in [0, 1] "
                         "(default 0)"),
    "amplitude": (float, None, "sine feed: relative amplitude, in [0, 1]"),
    "phase": (float, None, "square or sine feed: phase, a fraction of the period in [0, 1)"),
    "times": (list, None, "table feed: 1/gamma, the rows' times from 0, increasing", "time"),
    "J1s": (list, None, "table feed: v d, J1 at the rows' times", "flow2d"),
    "J2s": (list, None, "table feed: v d, J2 at the rows' times", "flow2d"),
    "interpolation": (str, None, "table feed: 'step' (default) or 'linear'"),
    "repeat": (bool, None, "table feed: repeat with the period of the last row's time"),
}

#: the sections of a silo config; ``[flow]`` (the flow law, :data:`fipy_granular.config.flow.FLOW`)
#: is optional: a config without it has the paper's thin flow (and the hash it always had)
SCHEMA = {"mixture": MIXTURE, "silo": SILO, "feed": FEED, "run": RUN, "flow": FLOW}
#: the sections a resolved config holds only when they were given
OPTIONAL = ("flow",)
#: the values of silo.surface_renewal: those of :data:`fipy_granular.numerics.deposit.RENEWALS`
#: (the schema builds on the numerics' rules only; tests/test_wavelength_closure.py checks
#: that the two agree)
RENEWALS = ("mixed", "stacked")


def _shear(cfg):
    """The thick law's shear rate (units of gamma) of a config, or None (thin law)."""
    f = cfg.get("flow") or {}
    return f["shear_rate"] if f.get("law") == "thick" else None


def _cos2(cfg):
    """The uphill factor of the estimates (:func:`~fipy_granular.numerics.stepping.nominal_cos2`)."""
    m = cfg["mixture"]
    return nominal_cos2(m["theta11"], m["theta22"], cfg["silo"]["small_angle"])


def _steps(cfg, duration):
    """Time steps of a run of ``duration`` (1/gamma): the model's step at the peak feed, and
    a step more for each breakpoint of a schedule (the steps land on each)."""
    s, f = cfg["silo"], cfg["feed"]
    edges = 0 if f.get("kind", "constant") == "constant" else \
        feed_schedule(cfg).edge_count(0.0, duration)
    return duration / estimate_dt_slab(s["length"] / s["nx"], peak_feed(cfg), cfg["run"],
                                       _cos2(cfg), _shear(cfg), nominal_fastest(cfg)) + edges


FEED_KEYS = {"constant": ("J1", "J2"), "square": ("J1", "J2", "period", "duty", "low", "phase"),
              "sine": ("J1", "J2", "period", "amplitude", "phase"),
              "table": ("times", "J1s", "J2s", "interpolation", "repeat")}


def feed_schedule(cfg, flux=1.0, time=1.0):
    """The feed of a resolved silo config as a schedule of :mod:`fipy_granular.physics.feed`.

    ``flux`` and ``time`` scale the config's units (v d and 1/gamma) to the
    mixture's.
    """
    from ...physics import feed
    f = cfg["feed"]
    kind = f["kind"]
    args = {k: f[k] for k in FEED_KEYS[kind] if f.get(k) is not None}
    for k in ("J1", "J2"):
        if k in args:
            args[k] *= flux
    for k in ("J1s", "J2s"):
        if k in args:
            args[k] = [j * flux for j in args[k]]
    if "period" in args:
        args["period"] *= time
    if "times" in args:
        args["times"] = [t * time for t in args["times"]]
    try:
        return feed.from_dict({"kind": kind, **args})
    except ParameterError as exc:
        text = " ".join(str(exc).split())
        if text.startswith("feed ") and not text.startswith("feed ="):
            raise ConfigError(f"feed.{text[5:]}") from None  # "feed duty = 2.0: ..."
        why = text.split(": ", 1)[-1]
        raise ConfigError(f"feed.kind = {quote(kind)}: {why}") from None


def peak_feed(cfg):
    """The largest influx ``J1 + J2`` of a silo config's feed (it sets the rolling layer)."""
    f = cfg["feed"]
    if f.get("kind", "constant") == "constant":
        return f["J1"] + f["J2"]
    return feed_schedule(cfg).max_rate()


def check_feed(cfg):
    """The [feed] keys fit its kind; the schedule builds (ConfigError naming the key)."""
    f = cfg["feed"]
    if f["kind"] not in FEED_KEYS:
        raise ConfigError(f"feed.kind = {quote(f['kind'])}: must be one of "
                          f"{', '.join(FEED_KEYS)}")
    used = set(FEED_KEYS[f["kind"]]) | {"kind", "J1", "J2"}
    for key, value in f.items():
        if key not in used and value is not None and key not in ("J1", "J2"):
            raise ConfigError(f"feed.{key} = {quote(value)}: not used by a feed of kind "
                              f"{f['kind']!r} (its keys: {', '.join(FEED_KEYS[f['kind']])})")
    if f["kind"] in ("square", "sine") and f["period"] is None:
        raise ConfigError(f"feed.period: missing (a {f['kind']} feed needs its period)")
    if f["kind"] == "constant":
        return None  # J1, J2 are checked with the other keys
    for key in ("J1s", "J2s"):  # a table's rows: the cap of a constant feed, each
        for k, j in enumerate(f.get(key) or ()):
            if not INFLUX.holds(j):
                raise ConfigError(f"feed.{key}[{k}] = {quote(j)}: {INFLUX.text()}")
    return feed_schedule(cfg)


def fill_time(cfg, poured, schedule=None, scale=1.0):
    """The time the config's feed (times ``scale``) takes to pour ``poured`` (exactly).

    A constant feed: ``poured / (J_1 + J_2)``; a schedule: its
    :meth:`~fipy_granular.physics.feed.Constant.time_to_pour` (a table that ends
    low pours the rest far more slowly).  The plan and the step check use it.
    """
    f = cfg["feed"]
    if f.get("kind", "constant") == "constant":
        return poured / ((f["J1"] + f["J2"]) * scale)
    schedule = feed_schedule(cfg) if schedule is None else schedule
    try:
        return schedule.time_to_pour(poured / scale)
    except ParameterError:
        raise ConfigError(f"run.rise = {quote(cfg['run']['rise'])}: the feed stops before the "
                          "silo is filled that far; give run.duration or a feed that goes "
                          "on") from None


def plan(cfg, base_dir=None):
    """Derived numbers of a run (model units): floor, heap area, duration, height."""
    import numpy as np
    m, s, f, r = cfg["mixture"], cfg["silo"], cfg["feed"], cfg["run"]
    L = s["length"]
    x = (np.arange(s["nx"]) + 0.5) / s["nx"]
    floor = geometry_floor(s["geometry"], x, base_dir, "silo.geometry") * L
    mean_angle = 0.5 * (m["theta11"] + m["theta22"])
    slope = math.tan(math.radians(max(m["theta11"], m["theta22"], m["theta12"], m["theta21"])))
    heap = heap_line(floor, floor[0], math.tan(math.radians(mean_angle)), x, L)
    if s["initial"] == "heap":
        ang = mean_angle if s["heap_angle"] is None else s["heap_angle"]
        initial = heap_line(floor, floor[0], math.tan(math.radians(ang)), x, L)
    else:
        initial = floor
    schedule = feed_schedule(cfg) if f.get("kind", "constant") != "constant" else None
    J = f["J1"] + f["J2"] if schedule is None else None
    area = area_to_heap(heap, initial, L, s["nx"])
    if r["duration"] is not None:
        duration = r["duration"]
        poured = duration * J if schedule is None else sum(schedule.total(0.0, duration))
    else:
        poured = area + r["rise"] * L
        duration = fill_time(cfg, poured, schedule)
    # the margin over the heap: 5 d, or the peak feed's rolling layer, which the first step
    # (nothing rolls yet: no uphill limit) may lay in the pour column at once
    margin = max(5.0, peak_feed(cfg))
    need = fill_height(initial, floor[0], slope, x, poured, L, margin, L)
    return dict(floor=floor, initial=initial, duration=duration, poured=poured, need=need,
                area_to_heap=area)


def estimate(cfg):
    """Resources of a silo config, before anything is allocated.

    Returns a dict: ``nx``, ``ny``, ``cells`` (nx ny), ``steps`` (estimated
    time steps), ``memory_bytes`` (the deposit's float64 (ny, nx) arrays,
    ten counted for the working copies, plus a checkpoint and a frame),
    ``frame_bytes`` (one frame before compression, as the writer writes it:
    :func:`.output.frame_bytes`), ``checkpoint_bytes``, ``frames`` and
    ``disk_bytes`` (every frame when ``run.vtk`` and an XDMF series' mesh,
    plus the checkpoint).
    """
    s, r = cfg["silo"], cfg["run"]
    p = plan(cfg)
    out = column_sizes(s["nx"], s["ny"], r["frames"], r["vtk"])
    # a frame: what the writer writes (output.frame_bytes: its arrays, before compression),
    # and an XDMF series' mesh, once; the surface line with the flow law's per-cell states
    states = cell_state_names(cfg)
    frame = frame_bytes(s["nx"], s["ny"], r, mesh=False, states=states)
    once = frame_bytes(s["nx"], s["ny"], r, states=states) - frame
    out["disk_bytes"] += ((r["frames"] + 1) * (frame - out["frame_bytes"]) + once
                          if r["vtk"] else 0)
    out["frame_bytes"] = frame
    out["steps"] = int(math.ceil(_steps(cfg, p["duration"])))
    return out


def _check_steps(cfg, area):
    """Refuse a run of more than LIMITS['steps'] time steps, naming the key that made it long."""
    s, f, r = cfg["silo"], cfg["feed"], cfg["run"]
    L, nx, peak = s["length"], s["nx"], peak_feed(cfg)
    schedule = None if f.get("kind", "constant") == "constant" else feed_schedule(cfg)

    def steps(L=L, nx=nx, J=peak, rise=r["rise"], duration=r["duration"], shear=_shear(cfg),
              **run):
        # the peak feed J sets the step; the feed scaled with it, the duration (exactly)
        d = duration if duration is not None else fill_time(cfg, area + rise * L, schedule,
                                                            J / peak)
        edges = 0 if schedule is None else schedule.edge_count(0.0, d)
        return d / estimate_dt_slab(L / nx, J, {**r, **run}, _cos2(cfg), shear,
                                    nominal_fastest(cfg)) + edges

    total = steps()
    if total <= LIMITS["steps"]:
        return
    d = r["duration"] if r["duration"] is not None else fill_time(cfg, area + r["rise"] * L,
                                                                   schedule)
    if schedule is not None and 2 * schedule.edge_count(0.0, d) > total:
        key = "feed.period" if f["kind"] in ("square", "sine") else "feed.times"
        raise ConfigError(f"{key} = {quote(f[key[5:]])}: the run would take about {total:.3g} "
                          f"time steps (a step per edge of the feed, {d:.3g} / gamma of "
                          f"pouring), more than the limit of {LIMITS['steps']:.3g}; give a "
                          "longer period")
    if f["kind"] == "table" and not f["repeat"] and d > 10 * schedule.period:
        key = "feed.J1s" if f["J1s"][-1] >= f["J2s"][-1] else "feed.J2s"
        raise ConfigError(f"{key} = {quote(f[key[5:]])}: the table ends at a feed so low that "
                          f"the fill would pour for {d:.3g} / gamma (about {total:.3g} time "
                          f"steps, more than the limit of {LIMITS['steps']:.3g}); end it higher, "
                          "repeat it or give run.duration")
    defaults = {k: RUN[k][1] for k in ("rise", "cfl", "gamma_dt", "fast_cfl", "fast_uphill")}
    # each suspect: the factor by which the steps would drop at the key's usual value
    blame = []
    if r["duration"] is not None:
        blame.append(("run.duration", total / steps(duration=None, rise=defaults["rise"])))
    else:
        blame.append(("run.rise", total / steps(rise=min(r["rise"], defaults["rise"]))))
    blame.append(("feed.J1" if f["J1"] >= f["J2"] else "feed.J2", total / steps(J=1.0)))
    blame.append(("silo.nx", total / steps(nx=min(nx, default_cells(L)))))
    blame.append(("run.cfl", total / steps(cfl=max(r["cfl"], defaults["cfl"]))))
    blame.append(("run.gamma_dt", total / steps(gamma_dt=max(r["gamma_dt"],
                                                              defaults["gamma_dt"]))))
    if r["stepping"] == "fast":
        for name in ("fast_cfl", "fast_uphill"):
            blame.append((f"run.{name}", total / steps(**{name: max(r[name], defaults[name])})))
    leads, clause = shear_blame(cfg, total, LIMITS["steps"],
                                lambda alt: steps(shear=_shear(alt)))
    # a factor inf / inf (a step key of 1e-320 makes every estimate infinite) is no lead
    key = "flow.shear_rate" if leads else max(
        blame, key=lambda kv: -1.0 if math.isnan(kv[1]) else kv[1])[0]
    section, field = key.split(".")
    advice = (f"raise {key}" if section == "run" and field in ("cfl", "gamma_dt", "fast_cfl",
                                                               "fast_uphill") else
              f"lower {'flow.shear_rate, ' if clause else ''}run.rise or run.duration, or "
              "coarsen silo.nx")
    raise ConfigError(f"{key} = {quote(cfg[section][field])}: the run would take about "
                      f"{total:.3g} time steps, more than the limit of {LIMITS['steps']:.3g} "
                      f"({advice}){clause}")


def _check_memory(cfg, ny, ny_key, lower=False):
    """Refuse a deposit that does not fit in the available memory (``lower``: ny a lower bound)."""
    s, r = cfg["silo"], cfg["run"]
    nx = s["nx"]
    key = "silo.nx" if columns_lead(nx, ny) else ny_key
    if key == "silo.nx" and nx == default_cells(s["length"]):
        key = "silo.length"  # the default grid of the width (whether or not nx was written)
    section, field = key.split(".")
    # a size that is the default grid's (2 cells per grain size) says how to coarsen it
    hint = "" if key in ("silo.nx", "silo.ny") else (
        "; or coarser cells than the default d/2: set silo.nx and silo.ny (README, 'The grid "
        "follows the width', gives the layers' error for cells up to 4 d)")
    check_memory(column_sizes(nx, ny, r["frames"], r["vtk"])["memory_bytes"], key,
                 cfg[section][field], f"{nx} x {ny} deposit cells", lower, ConfigError, hint)


def resolve(cfg, base_dir=None):
    """Fill the defaults of a silo config that depend on other keys, check every value and size."""
    s, f, r = cfg["silo"], cfg["feed"], cfg["run"]
    lim = LIMITS
    length_ok = LENGTH.holds(s["length"])
    if s["nx"] is None:  # the default follows the width: 2 cells per grain size
        s["nx"] = default_cells(s["length"]) if length_ok else 3
    # the ranges the model's constructor checks too (config/base.py: Range)
    checks = [LENGTH.entry("silo.length", s["length"]), SLOPE_CELLS.entry("silo.nx", s["nx"]),
              SURFACE_LAYER.entry("silo.surface_layer", s["surface_layer"]),
              ("silo.initial", s["initial"] in ("empty", "heap"), "must be 'empty' or 'heap'"),
              ("silo.surface_renewal", s.get("surface_renewal") in (None,) + RENEWALS,
               "must be 'mixed' or 'stacked'"),
              INFLUX.entry("feed.J1", f["J1"]), INFLUX.entry("feed.J2", f["J2"]),
              RISE.entry("run.rise", r["rise"]),
              ("run.output", r["output"] in (None, "vtk", "xdmf"), "must be 'vtk' or 'xdmf'"),
              ("run.precision", r["precision"] in (None, "float64", "float32"),
               "must be 'float64' or 'float32'"),
              ("run.fields", r["fields"] in (None, "all", "lab"), "must be 'all' or 'lab'")]
    check_run(cfg, checks)
    if s.get("surface_renewal", "") is None:
        # left out: the default, and no trace in the resolved config (its hash stays that of
        # every silo config before the key existed)
        del s["surface_renewal"]
    if "flow" in cfg:
        check_flow(cfg)
    schedule = check_feed(cfg)
    J = sum(schedule.mean()) if schedule is not None else f["J1"] + f["J2"]
    if f["kind"] != "constant" and not MIN_INFLUX.holds(J):
        raise ConfigError(f"feed.kind = {quote(f['kind'])}: the mean feed {J:.3g} "
                          f"{MIN_INFLUX.text()}")
    if not MIN_INFLUX.holds(J):
        key = "feed.J1" if f["J1"] > f["J2"] else "feed.J2"
        raise ConfigError(f"{key} = {quote(f[key[5:]])}: J1 + J2 = {J:.3g} {MIN_INFLUX.text()}")
    if s["heap_angle"] is not None:  # the repose angles' check: degrees, not radians
        try:
            check_angle("heap_angle", s["heap_angle"])
        except ParameterError as exc:
            raise ConfigError(f"silo.{exc}") from None
    if r["duration"] is not None and not DURATION.holds(r["duration"]):
        raise ConfigError(f"run.duration = {quote(r['duration'])}: {DURATION.text()}")
    if s["height"] is not None and not HEIGHT.holds(s["height"]):
        raise ConfigError(f"silo.height = {quote(s['height'])}: {HEIGHT.text()}")
    if s["ny"] is not None and not ROWS.holds(s["ny"]):
        raise ConfigError(f"silo.ny = {quote(s['ny'])}: {ROWS.text()}")
    # the geometry file: found, a small regular file, a valid floor (a few points only)
    path, stored = geometry_source(s["geometry"], base_dir, "silo.geometry")
    floor_points(path, s["geometry"], "silo.geometry")
    s["geometry"] = stored
    # before any array of nx: lower bounds of the steps (no heap area) and of the rows
    _check_steps(cfg, 0.0)
    poured_lb = r["duration"] * J if r["duration"] is not None else r["rise"] * s["length"]
    ny_key = _rows_key(cfg, poured_lb)
    ny_lb = (s["ny"] if s["ny"] is not None else
             default_rows(s["height"] if s["height"] is not None
                          else poured_lb / s["length"] + 5.0, columns=_row_columns(s)))
    _check_memory(cfg, max(ny_lb, 1), ny_key, lower=s["ny"] is None and s["height"] is None)
    p = plan(cfg)
    _check_steps(cfg, p["area_to_heap"])
    if s["height"] is None:
        height = float(math.ceil(p["need"]))
        if height > lim["height"]:
            key = _height_key(cfg, p["poured"])
            section, field = key.split(".")
            raise ConfigError(f"{key} = {quote(cfg[section][field])}: the deposit would be "
                              f"{height:.3g} grain sizes high, more than {lim['height']:g}")
        s["height"] = height
    elif s["height"] < p["need"]:
        raise ConfigError(f"silo.height = {quote(s['height'])}: the fill needs about "
                          f"{math.ceil(p['need'])} grain sizes (poured {p['poured']:.4g} "
                          f"over L = {s['length']:g} plus the slope); raise it or lower "
                          f"{'run.duration' if r['duration'] is not None else 'run.rise'}")
    if s["ny"] is None:
        ny = default_rows(s["height"], columns=_row_columns(s))
        if ny > lim["cells_1d"]:
            key = ny_key
            section, field = key.split(".")
            raise ConfigError(f"{key} = {quote(cfg[section][field])}: the deposit would need "
                              f"{ny} cell rows, more than {lim['cells_1d']}")
        _check_memory(cfg, ny, ny_key)
        s["ny"] = ny
    else:
        _check_memory(cfg, s["ny"], ny_key)
    # the frames' defaults follow the size (geometries/silo/output.py, frame_defaults)
    for key, value in zip(("output", "precision", "fields"), frame_defaults(s["nx"], s["ny"])):
        if r[key] is None:
            r[key] = value


def _row_columns(s):
    """The columns of the default rows' cell budget (numerics.state.default_rows), or None:
    a "stacked" surface renewal reads the rows (its wavelength moves by 10% at rows of 2 d,
    scripts/grid_convergence.py --renewal stacked), so its rows stay d/2."""
    return None if s.get("surface_renewal") == "stacked" else s["nx"]


def _rows_key(cfg, poured):
    """The key that sets the number of cell rows: silo.ny, else what sets the height."""
    return "silo.ny" if cfg["silo"]["ny"] is not None else _height_key(cfg, poured)


def _height_key(cfg, poured):
    """The key that sets the deposit's height: silo.height, run.rise (duration) or silo.length."""
    s, r = cfg["silo"], cfg["run"]
    if s["height"] is not None:
        return "silo.height"
    # the default height is the slope (about L) plus the poured volume over L
    if poured / s["length"] >= s["length"]:
        return "run.duration" if r["duration"] is not None else "run.rise"
    return "silo.length"


def build(cfg):
    """A :class:`~.model.Silo` from a resolved config, and the run plan (model units):
    ``(silo, dict(until, grain_size, gamma))``."""
    from .model import Silo
    m, s, r = cfg["mixture"], cfg["silo"], cfg["run"]
    mix = mixture_from_config(m)
    d = mix.grain_size
    p = plan(cfg)
    initial = "heap" if s["initial"] == "heap" else "empty"
    flow = flow_from_config(cfg.get("flow"), d, mix.gamma, mix.v)
    silo = Silo(mix, s["length"] * d, s["nx"], s["height"] * d, s["ny"],
                feed=feed_schedule(cfg, flux=mix.v * d, time=1.0 / mix.gamma), initial=initial,
                heap_angle=s["heap_angle"], surface_layer=s["surface_layer"] * d,
                small_angle=s["small_angle"], floor=p["floor"] * d, backend=r["backend"],
                cfl=r["cfl"], gamma_dt=r["gamma_dt"], stepping=r["stepping"],
                fast_cfl=r["fast_cfl"], fast_uphill=r["fast_uphill"], flow=flow,
                surface_renewal=s.get("surface_renewal") or "mixed")
    return silo, dict(until=p["duration"] / mix.gamma, grain_size=d, gamma=mix.gamma)
