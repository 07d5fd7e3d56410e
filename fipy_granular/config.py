"""Run configurations: one TOML schema for the command line and the Python API.

Units: lengths are in grain sizes ``d = v / gamma`` (eq. gamma), times in
``1 / gamma``, rates (``x0``, ``dx12``) in units of gamma and influxes in
``v d`` (so ``J = 1`` is a rolling layer one grain thick at the pour point).
:func:`resolve` fills every default and checks every value; :func:`build`
turns a resolved config into a :class:`~fipy_granular.silo.Silo` and the
duration and output schedule of the run.
"""

import difflib
import hashlib
import json
import math
import tomllib
from pathlib import Path

from . import presets
from .mixture import Mixture, ParameterError

__all__ = ["ConfigError", "SCHEMA", "resolve", "load", "read_toml", "build", "to_toml",
           "config_hash", "example_toml", "geometry_floor", "mixture_from_config"]



def _meshes_dir():
    """The geometry files: installed package data, else ``meshes/`` beside the sources."""
    try:
        from importlib.resources import files
        path = Path(str(files("fipy_granular.meshes")))
        if path.is_dir():
            return path
    except (ImportError, ModuleNotFoundError, TypeError):
        pass
    return Path(__file__).resolve().parents[1] / "meshes"


MESHES = _meshes_dir()


from .errors import ConfigError  # noqa: E402 (re-exported)


# section -> key -> (type, default, unit and meaning)
SCHEMA = {
    "mixture": {
        "preset": (str, "stratification", "a preset (see `fipy-granular presets`); the keys "
                                          "below override its values"),
        "theta11": (float, None, "degrees: repose angle of pure species 1"),
        "theta22": (float, None, "degrees: repose angle of pure species 2"),
        "theta12": (float, None, "degrees: repose angle of rolling 1 on static 2"),
        "theta21": (float, None, "degrees: repose angle of rolling 2 on static 1"),
        "x0": (float, None, "units of gamma: cross-amplification x_1 at theta11 (eq. xi)"),
        "dx12": (float, None, "units of gamma: Delta x_12 = x_1 - x_2 (eq. xi)"),
        "lam": (float, None, "dimensionless: percolation strength lambda >= 0"),
        "gamma": (float, 1.0, "1/time: collision frequency (the config's time unit is 1/gamma)"),
        "v": (float, 1.0, "length/time: speed of the rolling grains"),
    },
    "silo": {
        "length": (float, 100.0, "grain sizes: width L, grains poured at x = L"),
        "nx": (int, 200, "cells along the slope"),
        "height": (float, None, "grain sizes: height kept as the deposit (default: enough)"),
        "ny": (int, None, "cell rows of the deposit (default: 2 per grain size)"),
        "geometry": (str, "rectangle", "silo floor: a file of meshes/ (rectangle, inclined, "
                                       "hopper) or a path to one"),
        "initial": (str, "empty", "'empty' or 'heap' (a heap at heap_angle from the wall's foot)"),
        "heap_angle": (float, None, "degrees: angle of the initial heap (default: mean repose)"),
        "surface_layer": (float, 1.0, "grain sizes: static surface layer the exchange sees"),
        "small_angle": (bool, False, "true: theta = dh/dx as in the paper; false: arctan"),
    },
    "feed": {
        "J1": (float, 0.5, "v d: influx of species 1 at the pour point"),
        "J2": (float, 0.5, "v d: influx of species 2 at the pour point"),
    },
    "run": {
        "rise": (float, 50.0, "grain sizes: pour until the surface has risen this much over a "
                              "heap resting on the wall (approximate)"),
        "duration": (float, None, "1/gamma: simulated time to run (overrides rise)"),
        "frames": (int, 40, "number of output frames (ParaView series, checkpoints)"),
        "vtk": (bool, True, "write the ParaView series"),
        "pictures": (bool, True, "write deposit.png and profiles.png at the end"),
        "checkpoint_seconds": (float, 30.0, "wall-clock seconds between checkpoints (taken at "
                                            "frames; 0: at every frame)"),
        "cfl": (float, 0.2, "convection CFL number v dt/dx"),
        "gamma_dt": (float, 0.1, "largest gamma dt"),
        "backend": (str, "numba", "'numba' (compiled loop) or 'fipy' (FiPy terms, slow)"),
    },
}

def _suggest(word, options):
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _check_type(where, value, kind):
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {value!r}: must be true or false")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} = {value!r}: must be an integer")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} = {value!r}: must be a number")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where} = {value!r}: must be finite")
        return value
    if not isinstance(value, str):
        raise ConfigError(f"{where} = {value!r}: must be a string")
    return value


def read_toml(path, what="config"):
    """The contents of a TOML file; a missing or broken file is a :class:`ConfigError`."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{what} = {str(path)!r}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{what} = {str(path)!r}: not valid TOML ({exc})") from None


def load(path):
    """Read a TOML config file and :func:`resolve` it."""
    return resolve(read_toml(path))


def resolve(raw=None):
    """Every key filled and checked; raises :class:`ConfigError` naming the bad key."""
    raw = {} if raw is None else raw
    if not isinstance(raw, dict):
        raise ConfigError(f"config = {raw!r}: must be a table of sections")
    out = {}
    for section in raw:
        if section not in SCHEMA:
            raise ConfigError(f"[{section}]: unknown section{_suggest(section, SCHEMA)}; "
                              f"known: {', '.join(SCHEMA)}")
        if not isinstance(raw[section], dict):
            raise ConfigError(f"[{section}] = {raw[section]!r}: must be a table of keys")
    for section, keys in SCHEMA.items():
        given = raw.get(section, {})
        for key in given:
            if key not in keys:
                raise ConfigError(f"{section}.{key}: unknown key{_suggest(key, keys)}")
        out[section] = {}
        for key, (kind, default, _) in keys.items():
            value = given.get(key, default)
            out[section][key] = None if value is None else _check_type(f"{section}.{key}",
                                                                       value, kind)
    _resolve_mixture(out)
    _resolve_silo(out)
    return out


def mixture_from_config(mix_cfg):
    """The :class:`Mixture` of a resolved ``[mixture]`` section."""
    params = {k: mix_cfg[k] for k in ("theta11", "theta22", "theta12", "theta21",
                                      "x0", "dx12", "lam")}
    g, v = mix_cfg["gamma"], mix_cfg["v"]
    try:
        return Mixture.canonical(params["theta11"], params["theta22"], params["theta12"],
                                 params["theta21"], x0=params["x0"] * g, dx12=params["dx12"] * g,
                                 gamma=g, v=v, lam=params["lam"],
                                 label=mix_cfg.get("preset") or "")
    except ParameterError as exc:
        raise ConfigError(f"mixture.{exc}") from None


def _resolve_mixture(cfg):
    m = cfg["mixture"]
    name = m["preset"]
    if name:
        try:
            base = presets.get(name)
        except ParameterError as exc:
            raise ConfigError(f"mixture.{exc}") from None
        for key, val in base.params().items():
            if key in ("gamma", "v"):
                continue
            if m[key] is None:
                m[key] = val if key not in ("x0", "dx12") else val / base.gamma
    missing = [k for k in ("theta11", "theta22", "theta12", "theta21", "x0") if m[k] is None]
    if missing:
        raise ConfigError(f"mixture.{missing[0]}: missing (give it or a preset)")
    m["dx12"] = 0.0 if m["dx12"] is None else m["dx12"]
    m["lam"] = 0.0 if m["lam"] is None else m["lam"]
    mixture_from_config(m)  # validates


def geometry_floor(name, x_over_l):
    """Floor height / L at positions x / L for a geometry file of ``meshes/``.

    A geometry file (TOML) has ``floor = [[x/L, y/L], ...]``: the vertices of
    the floor, piecewise linear, x/L ascending from 0 to 1.
    """
    import numpy as np
    path = Path(name)
    if not path.suffix:
        path = MESHES / f"{name}.toml"
    if not path.exists():
        known = sorted(p.stem for p in MESHES.glob("*.toml"))
        raise ConfigError(f"silo.geometry = {name!r}: no such geometry{_suggest(str(name), known)}; "
                          f"known: {', '.join(known)}")
    try:
        with open(path, "rb") as fh:
            pts = np.asarray(tomllib.load(fh)["floor"], dtype=float)
    except (tomllib.TOMLDecodeError, KeyError, ValueError, TypeError) as exc:
        raise ConfigError(f"silo.geometry = {name!r}: bad geometry file ({exc})") from None
    if (pts.ndim != 2 or pts.shape[1] != 2 or pts[0, 0] != 0.0 or pts[-1, 0] != 1.0
            or np.any(np.diff(pts[:, 0]) <= 0) or np.any(pts[:, 1] < 0)):
        raise ConfigError(f"silo.geometry = {name!r}: floor must be [x/L, y/L] points with x/L "
                          "rising from 0 to 1 and y/L >= 0")
    return np.interp(x_over_l, pts[:, 0], pts[:, 1])


def _plan(cfg):
    """Derived numbers of a run (model units): floor, heap area, duration, height."""
    import numpy as np
    m, s, f, r = cfg["mixture"], cfg["silo"], cfg["feed"], cfg["run"]
    L = s["length"]
    x = (np.arange(s["nx"]) + 0.5) / s["nx"]
    floor = geometry_floor(s["geometry"], x) * L
    mean_angle = 0.5 * (m["theta11"] + m["theta22"])
    slope = math.tan(math.radians(max(m["theta11"], m["theta22"], m["theta12"], m["theta21"])))
    heap_line = np.maximum(floor, floor[0] + math.tan(math.radians(mean_angle)) * x * L)
    if s["initial"] == "heap":
        ang = mean_angle if s["heap_angle"] is None else s["heap_angle"]
        initial = np.maximum(floor, floor[0] + math.tan(math.radians(ang)) * x * L)
    else:
        initial = floor
    J = f["J1"] + f["J2"]
    area_to_heap = max(float(np.sum(heap_line - initial) * L / s["nx"]), 0.0)
    if r["duration"] is not None:
        duration = r["duration"]
        poured = duration * J
    else:
        poured = area_to_heap + r["rise"] * L
        duration = poured / J
    need = float(np.max(np.maximum(initial, floor[0] + slope * x * L))) + poured / L + 5.0
    return dict(floor=floor, initial=initial, duration=duration, poured=poured, need=need)


def _resolve_silo(cfg):
    s, f, r = cfg["silo"], cfg["feed"], cfg["run"]
    checks = [("silo.length", s["length"] > 0, "must be > 0"),
              ("silo.nx", s["nx"] >= 3, "must be >= 3"),
              ("silo.surface_layer", s["surface_layer"] > 0, "must be > 0"),
              ("silo.initial", s["initial"] in ("empty", "heap"), "must be 'empty' or 'heap'"),
              ("feed.J1", f["J1"] >= 0, "must be >= 0"), ("feed.J2", f["J2"] >= 0, "must be >= 0"),
              ("run.rise", r["rise"] > 0, "must be > 0"),
              ("run.frames", r["frames"] >= 1, "must be >= 1"),
              ("run.checkpoint_seconds", r["checkpoint_seconds"] >= 0, "must be >= 0"),
              ("run.cfl", 0 < r["cfl"] <= 0.5, "must lie in (0, 0.5]"),
              ("run.gamma_dt", 0 < r["gamma_dt"] <= 0.5, "must lie in (0, 0.5]"),
              ("run.backend", r["backend"] in ("numba", "fipy"), "must be 'numba' or 'fipy'")]
    for key, ok, why in checks:
        if not ok:
            section, name = key.split(".")
            raise ConfigError(f"{key} = {cfg[section][name]!r}: {why}")
    if f["J1"] + f["J2"] <= 0:
        raise ConfigError(f"feed.J2 = {f['J2']!r}: J1 + J2 must be > 0")
    if s["heap_angle"] is not None and not 0 < s["heap_angle"] < 90:
        raise ConfigError(f"silo.heap_angle = {s['heap_angle']!r}: degrees in (0, 90)")
    if r["duration"] is not None and r["duration"] <= 0:
        raise ConfigError(f"run.duration = {r['duration']!r}: must be > 0")
    plan = _plan(cfg)
    if s["height"] is None:
        s["height"] = float(math.ceil(plan["need"]))
    elif s["height"] < plan["need"]:
        raise ConfigError(f"silo.height = {s['height']!r}: the fill needs about "
                          f"{math.ceil(plan['need'])} grain sizes (poured {plan['poured']:.4g} "
                          f"over L = {s['length']:g} plus the slope); raise it or lower run.rise")
    if s["ny"] is None:
        s["ny"] = int(math.ceil(2 * s["height"]))
    elif s["ny"] < 1:
        raise ConfigError(f"silo.ny = {s['ny']!r}: must be >= 1")
    if s["nx"] * s["ny"] > 2e7:
        raise ConfigError(f"silo.ny = {s['ny']!r}: {s['nx']} x {s['ny']} deposit cells is too many")


def build(cfg):
    """A :class:`Silo` from a resolved config, and the run plan (model units)."""
    from .silo import Silo
    m, s, f, r = cfg["mixture"], cfg["silo"], cfg["feed"], cfg["run"]
    mix = mixture_from_config(m)
    d = mix.grain_size
    plan = _plan(cfg)
    initial = "heap" if s["initial"] == "heap" else "empty"
    silo = Silo(mix, s["length"] * d, s["nx"], s["height"] * d, s["ny"],
                feed=(f["J1"] * mix.v * d, f["J2"] * mix.v * d), initial=initial,
                heap_angle=s["heap_angle"], surface_layer=s["surface_layer"] * d,
                small_angle=s["small_angle"], floor=plan["floor"] * d, backend=r["backend"],
                cfl=r["cfl"], gamma_dt=r["gamma_dt"])
    until = plan["duration"] / mix.gamma
    return silo, dict(until=until, every=until / r["frames"], grain_size=d, gamma=mix.gamma)


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float):
        return repr(v)
    return str(v)


def to_toml(cfg, comments=True):
    """A resolved config as TOML text (units as comments)."""
    lines = []
    for section, keys in SCHEMA.items():
        lines.append(f"[{section}]")
        for key, (_, _, help_text) in keys.items():
            value = cfg[section].get(key)
            if value is None:
                if comments:
                    lines.append(f"# {key} =   # {help_text}")
                continue
            tail = f"  # {help_text}" if comments else ""
            lines.append(f"{key} = {_toml_value(value)}{tail}")
        lines.append("")
    return "\n".join(lines)


def config_hash(cfg):
    """A short, stable id of a resolved config (the physics and the schedule)."""
    text = json.dumps(cfg, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def example_toml():
    """An annotated example config (the built-in default, every key shown)."""
    cfg = resolve({})
    head = ("# fipy_granular run configuration (TOML).\n"
            "# Lengths in grain sizes d = v/gamma, times in 1/gamma, rates in units of gamma,\n"
            "# influxes in v d.  Keys left out take the defaults shown here; the [mixture]\n"
            "# keys default to the preset's values.  `fipy-granular presets` lists presets.\n\n")
    return head + to_toml(cfg)
