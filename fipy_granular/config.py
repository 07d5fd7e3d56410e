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
import os
import re
import stat
import tomllib
from pathlib import Path

from . import presets
from .errors import quote
from .mixture import LAM_LIMIT, RATE_LIMIT, SCALE_RANGE, Mixture, ParameterError

__all__ = ["ConfigError", "SCHEMA", "resolve", "load", "read_toml", "build", "to_toml",
           "config_hash", "example_toml", "geometry_floor", "mixture_from_config", "estimate",
           "available_memory", "LIMITS"]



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


#: Caps of the config (checked by :func:`resolve` before anything is allocated).
LIMITS = dict(
    config_bytes=1 << 20,      # a config or sweep file
    geometry_bytes=64 << 10,   # a geometry file
    geometry_points=10000,     # vertices of a floor
    floor_height=10.0,         # y/L of a floor vertex
    length=1e6,                # grain sizes
    height=1e7,                # grain sizes
    cells_1d=10**7,            # nx, ny each
    surface_layer=1e3,         # grain sizes
    influx=1e3,                # v d, each of J1, J2
    min_influx=1e-6,           # v d, J1 + J2
    rise=1e6,                  # grain sizes
    duration=1e10,             # 1/gamma
    frames=10000,
    checkpoint_seconds=1e7,
    steps=2e9,                 # estimated time steps of a run
)

_MIX_BOUNDS = (f"within +-{RATE_LIMIT:g} gamma, x_1(theta11) = x0 > 0 and x_2(theta22) > 0")

# section -> key -> (type, default, unit and meaning)
SCHEMA = {
    "mixture": {
        "preset": (str, "stratification", "a preset (see `fipy-granular presets`); the keys "
                                          "below override its values, and the inequalities "
                                          "of the preset's case are checked"),
        "theta11": (float, None, "degrees: repose angle of pure species 1, in [2, 90) (less looks like radians)"),
        "theta22": (float, None, "degrees: repose angle of pure species 2, in [2, 90) (less looks like radians)"),
        "theta12": (float, None, "degrees: repose angle of rolling 1 on static 2, in [2, 90) (less looks like radians)"),
        "theta21": (float, None, "degrees: repose angle of rolling 2 on static 1, in [2, 90) (less looks like radians)"),
        "x0": (float, None, "units of gamma: cross-amplification x_1 at theta11 (eq. xi), "
                            + _MIX_BOUNDS),
        "dx12": (float, None, "units of gamma: Delta x_12 = x_1 - x_2 (eq. xi), within "
                              f"+-{RATE_LIMIT:g} gamma, x_2(theta22) > 0"),
        "lam": (float, None, f"dimensionless: percolation strength 0 <= lambda <= {LAM_LIMIT:g}"),
        "gamma": (float, 1.0, "1/time: collision frequency (the config's time unit is 1/gamma), "
                              f"in [{SCALE_RANGE[0]:g}, {SCALE_RANGE[1]:g}]"),
        "v": (float, 1.0, "length/time: speed of the rolling grains, in "
                          f"[{SCALE_RANGE[0]:g}, {SCALE_RANGE[1]:g}]"),
    },
    "silo": {
        "length": (float, 100.0, f"grain sizes: width L (<= {LIMITS['length']:g}), grains "
                                 "poured at x = L"),
        "nx": (int, 200, f"cells along the slope, 3 to {LIMITS['cells_1d']:g} (and the deposit "
                         "must fit in memory)"),
        "height": (float, None, "grain sizes: height kept as the deposit (default: enough)"),
        "ny": (int, None, "cell rows of the deposit (default: 2 per grain size), "
                          f"<= {LIMITS['cells_1d']:g}"),
        "geometry": (str, "rectangle", "silo floor: a file of meshes/ (rectangle, inclined, "
                                       "hopper) or a path to one (relative to the config "
                                       f"file, <= {LIMITS['geometry_bytes'] >> 10} KiB)"),
        "initial": (str, "empty", "'empty' or 'heap' (a heap at heap_angle from the wall's foot)"),
        "heap_angle": (float, None, "degrees: angle of the initial heap (default: mean repose)"),
        "surface_layer": (float, 1.0, "grain sizes: static surface layer the exchange sees, "
                                      f"<= {LIMITS['surface_layer']:g}"),
        "small_angle": (bool, False, "true: theta = dh/dx as in the paper; false: arctan"),
    },
    "feed": {
        "J1": (float, 0.5, f"v d: influx of species 1 at the pour point, <= {LIMITS['influx']:g}"),
        "J2": (float, 0.5, f"v d: influx of species 2 at the pour point, <= {LIMITS['influx']:g}; "
                           f"J1 + J2 >= {LIMITS['min_influx']:g}"),
        "kind": (str, "constant", "the feed in time: 'constant' (J1, J2), 'square' (J1, J2 "
                                  "for a fraction duty of each period, low times them "
                                  "otherwise), 'sine' (J (1 + amplitude sin(2 pi (t/period "
                                  "+ phase)))) or 'table' (times, J1s, J2s)"),
        "period": (float, None, "1/gamma: period of a square or sine feed"),
        "duty": (float, None, "square feed: high fraction of each period, in (0, 1] "
                              "(default 0.5)"),
        "low": (float, None, "square feed: the low feed as a factor of J1, J2, in [0, 1] "
                             "(default 0)"),
        "amplitude": (float, None, "sine feed: relative amplitude, in [0, 1]"),
        "phase": (float, None, "square or sine feed: phase, a fraction of the period in [0, 1)"),
        "times": (list, None, "table feed: 1/gamma, the rows' times from 0, increasing"),
        "J1s": (list, None, "table feed: v d, J1 at the rows' times"),
        "J2s": (list, None, "table feed: v d, J2 at the rows' times"),
        "interpolation": (str, None, "table feed: 'step' (default) or 'linear'"),
        "repeat": (bool, None, "table feed: repeat with the period of the last row's time"),
    },
    "run": {
        "rise": (float, 50.0, "grain sizes: pour until the surface has risen this much over a "
                              f"heap resting on the wall (approximate), <= {LIMITS['rise']:g}"),
        "duration": (float, None, "1/gamma: simulated time to run (overrides rise), "
                                  f"<= {LIMITS['duration']:g}; a run of more than about "
                                  f"{LIMITS['steps']:g} time steps is refused"),
        "frames": (int, 40, "number of output frames (ParaView series, checkpoints), 1 to "
                            f"{LIMITS['frames']}"),
        "vtk": (bool, True, "write the ParaView series"),
        "output": (str, "vtk", "the 2-D silo's series: 'vtk' (.pvd of .vti/.vtp) or 'xdmf' "
                               "(one XDMF + HDF5 series of the deposit; for large runs)"),
        "precision": (str, "float64", "'float64' or 'float32' for the arrays of the frames "
                                      "meant for viewing (checkpoints are always exact)"),
        "fields": (str, "all", "'all' cell arrays of the deposit in each frame, or 'lab': "
                               "phi1, fill, t_laid only (a third of the size)"),
        "pictures": (bool, True, "write the pictures at the end (silo and cylinder: deposit.png, "
                                 "profiles.png; drum: drum.png, segregation.png, drum.gif)"),
        "checkpoint_seconds": (float, 30.0, "wall-clock seconds between checkpoints (taken at "
                                            "frames; 0: at every frame), <= 1e7"),
        "stepping": (str, "fast", "'fast' (the exchange integrated exactly over a step, steps "
                                  "limited by the outflow and uphill CFL numbers) or "
                                  "'reference' (the explicit scheme: cfl and gamma_dt)"),
        "fast_cfl": (float, 1.0, "fast stepping: outflow CFL number v n dt/dx, in (0, 1]"),
        "fast_uphill": (float, 0.8, "fast stepping: uphill CFL number gamma R cos^2(theta) "
                                    "dt/dx, in (0, 1]"),
        "cfl": (float, 0.2, "reference stepping: convection CFL number v dt/dx, in (0, 0.5]"),
        "gamma_dt": (float, 0.1, "reference stepping: largest gamma dt, in (0, 0.5]"),
        "backend": (str, "numba", "'numba' (compiled loop) or 'fipy' (FiPy terms, slow)"),
    },
}

_PLAIN_NAME = re.compile(r"[A-Za-z0-9_.-]{1,40}")
_MESH_NAME = re.compile(r"[A-Za-z0-9_-]{1,100}")


def _name(word):
    """A key or section name as shown in a message: plain names as they are, others quoted."""
    return word if isinstance(word, str) and _PLAIN_NAME.fullmatch(word) else quote(word)


def _suggest(word, options):
    if not isinstance(word, str) or len(word) > 100:
        return ""
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _check_type(where, value, kind):
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {quote(value)}: must be true or false")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} = {quote(value)}: must be an integer")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} = {quote(value)}: must be a number")
        try:
            value = float(value)
        except OverflowError:
            raise ConfigError(f"{where} = {quote(value)}: must be finite") from None
        if not math.isfinite(value):
            raise ConfigError(f"{where} = {quote(value)}: must be finite")
        return value
    if kind is list:
        if not isinstance(value, list) or not 1 <= len(value) <= 10000:
            raise ConfigError(f"{where} = {quote(value)}: must be a list of 1 to 10000 numbers")
        return [_check_type(f"{where}[{k}]", v, float) for k, v in enumerate(value)]
    if not isinstance(value, str):
        raise ConfigError(f"{where} = {quote(value)}: must be a string")
    return value


# ------------------------------------------------------------------ reading files
def _read_text(path, where, limit):
    """The UTF-8 text of a regular file of at most ``limit`` bytes (symlinks followed).

    Devices, pipes, sockets and directories are refused before they are opened
    for reading, so ``/dev/zero`` or a FIFO neither hangs nor fills memory.
    Messages never quote the file's contents.
    """
    real = os.path.realpath(path)
    try:
        info = os.stat(real)
    except (FileNotFoundError, NotADirectoryError):
        raise ConfigError(f"{where}: no such file") from None
    except PermissionError:
        raise ConfigError(f"{where}: cannot be read (permission denied)") from None
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{where}: cannot be read ({getattr(exc, 'strerror', None) or exc})") \
            from None
    if stat.S_ISDIR(info.st_mode):
        raise ConfigError(f"{where}: is a directory, not a file")
    if not stat.S_ISREG(info.st_mode):
        raise ConfigError(f"{where}: not a regular file (a device, pipe or socket)")
    if info.st_size > limit:
        raise ConfigError(f"{where}: {info.st_size} bytes, larger than the limit of "
                          f"{_size(limit)}")
    try:
        fd = os.open(real, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):  # swapped since the stat
                raise ConfigError(f"{where}: not a regular file (a device, pipe or socket)")
            data = fh.read(limit + 1)
    except PermissionError:
        raise ConfigError(f"{where}: cannot be read (permission denied)") from None
    except OSError as exc:
        raise ConfigError(f"{where}: cannot be read ({exc.strerror or type(exc).__name__})") \
            from None
    if len(data) > limit:
        raise ConfigError(f"{where}: larger than the limit of {_size(limit)}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{where}: not UTF-8 text (a binary or UTF-16 file?), bad byte at "
                          f"offset {exc.start}") from None
    return text[1:] if text.startswith("\ufeff") else text


def _size(n):
    if n >= 1 << 20:
        return f"{n / (1 << 20):g} MiB"
    return f"{n / 1024:g} KiB"


_TOML_POSITION = re.compile(r"\(at (line \d+, column \d+|end of document)\)")


def _parse_toml(text, where):
    """``tomllib.loads`` whose errors name the position only (never the contents)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        pos = _TOML_POSITION.search(str(exc))
        raise ConfigError(f"{where}: not valid TOML" + (f" (at {pos.group(1)})" if pos else "")) \
            from None
    except RecursionError:
        raise ConfigError(f"{where}: not valid TOML (tables or arrays nested too deeply)") \
            from None
    except (ValueError, TypeError, OverflowError, MemoryError) as exc:
        raise ConfigError(f"{where}: not valid TOML ({type(exc).__name__})") from None


def read_toml(path, what="config", limit=None):
    """The contents of a TOML file; a missing, broken or too large file is a :class:`ConfigError`.

    The file must be a regular file (after symlinks) of at most ``limit``
    bytes (default ``LIMITS["config_bytes"]``, 1 MiB), UTF-8 text.
    """
    limit = LIMITS["config_bytes"] if limit is None else int(limit)
    try:
        where = f"{what} = {quote(os.fspath(path))}"
    except TypeError:
        raise ConfigError(f"{what} = {quote(path)}: must be a path") from None
    return _parse_toml(_read_text(path, where, limit), where)


def load(path):
    """Read a TOML config file and :func:`resolve` it (paths relative to the file's folder)."""
    raw = read_toml(path)
    return resolve(raw, base_dir=Path(os.fspath(path)).parent)


# ------------------------------------------------------------------ resolving
def schema_of(raw):
    """The kind of model a config describes and its schema: the geometry section it holds.

    ``[silo]`` (the 2-D cell, also when no geometry section is given),
    ``[cylinder]`` or ``[drum]``; giving two of them is an error.
    """
    given = [k for k in SCHEMAS if k in raw] if isinstance(raw, dict) else []
    if len(given) > 1:
        raise ConfigError(f"[{given[1]}]: a config describes one geometry; it has "
                          f"{' and '.join(f'[{k}]' for k in given)}")
    kind = given[0] if given else "silo"
    return kind, SCHEMAS[kind]


def resolve(raw=None, base_dir=None):
    """Every key filled and checked; raises :class:`ConfigError` naming the bad key.

    ``base_dir`` is the folder a path ``silo.geometry`` is taken relative to
    (:func:`load` passes the config file's folder; default the current
    directory).  Sizes, the time-step count and the memory are estimated and
    capped before any array is allocated (:func:`estimate`).  The geometry
    section (``[silo]``, ``[cylinder]`` or ``[drum]``) says which model is
    run (:func:`schema_of`).
    """
    raw = {} if raw is None else raw
    if not isinstance(raw, dict):
        raise ConfigError(f"config = {quote(raw)}: must be a table of sections")
    from . import units
    raw, record = units.to_grain_units(raw)  # quantities ("30 cm") -> grain units
    try:
        out = _resolve_grain_units(raw, base_dir)
    except ConfigError as exc:
        raise ConfigError(units.describe_error(record, str(exc))) from None
    if units.has_units(record):
        out["units"] = units.units_section(record)
    return out


def _resolve_grain_units(raw, base_dir):
    kind, schema = schema_of(raw)
    known = set(schema) | set(SCHEMAS)
    for section in raw:
        if section not in schema:
            if section in known:
                raise ConfigError(f"[{_name(section)}]: not a section of a {kind} config "
                                  f"(known: {', '.join(schema)})")
            raise ConfigError(f"[{_name(section)}]: unknown section{_suggest(section, known)}; "
                              f"known: {', '.join(schema)}")
        if not isinstance(raw[section], dict):
            raise ConfigError(f"[{section}] = {quote(raw[section])}: must be a table of keys")
    out = {}
    for section, keys in schema.items():
        given = raw.get(section, {})
        for key in given:
            if key not in keys:
                if section == "feed" and schema is not SCHEMA and key in SCHEMA["feed"]:
                    raise ConfigError(f"feed.{_name(key)}: only the 2-D silo's feed has it (feed "
                                      "schedules are for the [silo]; this feed is constant: "
                                      f"{', '.join(keys)})")
                raise ConfigError(f"{section}.{_name(key)}: unknown key{_suggest(key, keys)}")
        out[section] = {}
        for key, (kind_, default, _) in keys.items():
            value = given.get(key, default)
            out[section][key] = None if value is None else _check_type(f"{section}.{key}",
                                                                       value, kind_)
    _resolve_mixture(out)
    RESOLVERS[kind](out, base_dir)
    return out


def mixture_from_config(mix_cfg):
    """The :class:`Mixture` of a resolved ``[mixture]`` section.

    The model checks its parameters (:meth:`Mixture.canonical`); its
    :class:`ParameterError` becomes a :class:`ConfigError` of ``mixture.KEY``,
    with the value as the config gives it (rates in units of gamma).
    """
    params = {k: mix_cfg[k] for k in ("theta11", "theta22", "theta12", "theta21",
                                      "x0", "dx12", "lam")}
    g, v = mix_cfg["gamma"], mix_cfg["v"]
    try:
        return Mixture.canonical(params["theta11"], params["theta22"], params["theta12"],
                                 params["theta21"], x0=params["x0"] * g, dx12=params["dx12"] * g,
                                 gamma=g, v=v, lam=params["lam"],
                                 label=mix_cfg.get("preset") or "")
    except ParameterError as exc:
        text = str(exc)
        for key in ("x0", "dx12"):  # the model sees x0 gamma: show the config's value
            if text.startswith(f"{key} = ") and ": " in text:
                text = f"{key} = {quote(params[key])}: {text.split(': ', 1)[1]}"
        raise ConfigError(f"mixture.{text}") from None


def _resolve_mixture(cfg):
    m = cfg["mixture"]
    name = m["preset"]
    case = None
    if name:
        try:
            base = presets.get(name)
            case = presets.case_of(name)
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
    mix = mixture_from_config(m)  # validates
    if case is not None:
        try:
            presets.check_case(mix, case)
        except ParameterError as exc:
            raise ConfigError(f"mixture.preset = {quote(name)}: {exc}; the overrides break "
                              f"the preset's case (give preset = \"\" to use these values "
                              "without it)") from None


# ------------------------------------------------------------------ geometry
def _geometry_source(name, base_dir=None, key="silo.geometry"):
    """``(path, stored)`` of a ``silo.geometry`` value.

    A bare name (no slash, no suffix) is a file of ``meshes/``; anything
    else is a path, relative to ``base_dir`` (default the current directory),
    stored as an absolute path so that a resolved config finds it from anywhere.
    """
    where = f"{key} = {quote(name)}"
    if not isinstance(name, str) or not name or "\x00" in name:
        raise ConfigError(f"{where}: must be a geometry name or a path")
    bare = "/" not in name and os.sep not in name and not Path(name).suffix
    if bare:
        path = MESHES / f"{name}.toml"
        if not _MESH_NAME.fullmatch(name) or not path.is_file():
            known = sorted(p.stem for p in MESHES.glob("*.toml"))
            raise ConfigError(f"{where}: no such geometry{_suggest(name, known)}; "
                              f"known: {', '.join(known)} (or a path to a file)")
        return path, name
    path = Path(name)
    if not path.is_absolute():
        path = Path(os.getcwd() if base_dir is None else base_dir) / path
    stored = os.path.normpath(os.path.abspath(path))
    return Path(stored), stored


def _floor_points(path, name):
    """The checked ``floor`` vertices of a geometry file, shape (n, 2)."""
    import numpy as np
    where = f"silo.geometry = {quote(name)}"
    data = _parse_toml(_read_text(path, where, LIMITS["geometry_bytes"]), where)
    if "floor" not in data:
        raise ConfigError(f"{where}: bad geometry file (no floor = [[x/L, y/L], ...])")
    floor = data["floor"]
    if not isinstance(floor, list) or not 2 <= len(floor) <= LIMITS["geometry_points"]:
        raise ConfigError(f"{where}: floor must be a list of 2 to {LIMITS['geometry_points']} "
                          "[x/L, y/L] points")
    if not all(isinstance(pt, list) and len(pt) == 2 and
               all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in pt)
               for pt in floor):
        raise ConfigError(f"{where}: floor must be [x/L, y/L] pairs of numbers")
    try:
        pts = np.asarray(floor, dtype=float)
    except (ValueError, TypeError, OverflowError):
        raise ConfigError(f"{where}: floor must be [x/L, y/L] pairs of finite numbers") from None
    if not np.all(np.isfinite(pts)):
        raise ConfigError(f"{where}: floor must be [x/L, y/L] pairs of finite numbers "
                          "(no nan or inf)")
    if (pts[0, 0] != 0.0 or pts[-1, 0] != 1.0 or np.any(np.diff(pts[:, 0]) <= 0)
            or np.any(pts[:, 1] < 0) or np.any(pts[:, 1] > LIMITS["floor_height"])):
        raise ConfigError(f"{where}: floor must be [x/L, y/L] points with x/L rising from 0 "
                          f"to 1 and 0 <= y/L <= {LIMITS['floor_height']:g}")
    return pts


def geometry_floor(name, x_over_l, base_dir=None):
    """Floor height / L at positions x / L for a geometry (a name of ``meshes/`` or a path).

    A geometry file (TOML) has ``floor = [[x/L, y/L], ...]``: the vertices of
    the floor, piecewise linear, x/L ascending from 0 to 1.  A path is taken
    relative to ``base_dir`` (default the current directory).
    """
    import numpy as np
    path, _ = _geometry_source(name, base_dir)
    return np.interp(x_over_l, *_floor_points(path, name).T)


# ------------------------------------------------------------------ plan and estimate
_FEED_KEYS = {"constant": ("J1", "J2"), "square": ("J1", "J2", "period", "duty", "low", "phase"),
              "sine": ("J1", "J2", "period", "amplitude", "phase"),
              "table": ("times", "J1s", "J2s", "interpolation", "repeat")}


def feed_schedule(cfg, flux=1.0, time=1.0):
    """The feed of a resolved silo config as a schedule of :mod:`fipy_granular.feed`.

    ``flux`` and ``time`` scale the config's units (v d and 1/gamma) to the
    mixture's.
    """
    from . import feed
    f = cfg["feed"]
    kind = f["kind"]
    args = {k: f[k] for k in _FEED_KEYS[kind] if f.get(k) is not None}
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


def _peak_feed(cfg):
    """The largest influx ``J1 + J2`` of a silo config's feed (it sets the rolling layer)."""
    f = cfg["feed"]
    if f.get("kind", "constant") == "constant":
        return f["J1"] + f["J2"]
    return feed_schedule(cfg).max_rate()


def _check_feed(cfg):
    """The [feed] keys fit its kind; the schedule builds (ConfigError naming the key)."""
    f = cfg["feed"]
    if f["kind"] not in _FEED_KEYS:
        raise ConfigError(f"feed.kind = {quote(f['kind'])}: must be one of "
                          f"{', '.join(_FEED_KEYS)}")
    used = set(_FEED_KEYS[f["kind"]]) | {"kind", "J1", "J2"}
    for key, value in f.items():
        if key not in used and value is not None and key not in ("J1", "J2"):
            raise ConfigError(f"feed.{key} = {quote(value)}: not used by a feed of kind "
                              f"{f['kind']!r} (its keys: {', '.join(_FEED_KEYS[f['kind']])})")
    if f["kind"] in ("square", "sine") and f["period"] is None:
        raise ConfigError(f"feed.period: missing (a {f['kind']} feed needs its period)")
    if f["kind"] == "constant":
        return None  # J1, J2 are checked with the other keys
    return feed_schedule(cfg)


def _plan(cfg, base_dir=None):
    """Derived numbers of a run (model units): floor, heap area, duration, height."""
    import numpy as np
    m, s, f, r = cfg["mixture"], cfg["silo"], cfg["feed"], cfg["run"]
    L = s["length"]
    x = (np.arange(s["nx"]) + 0.5) / s["nx"]
    floor = geometry_floor(s["geometry"], x, base_dir) * L
    mean_angle = 0.5 * (m["theta11"] + m["theta22"])
    slope = math.tan(math.radians(max(m["theta11"], m["theta22"], m["theta12"], m["theta21"])))
    heap_line = np.maximum(floor, floor[0] + math.tan(math.radians(mean_angle)) * x * L)
    if s["initial"] == "heap":
        ang = mean_angle if s["heap_angle"] is None else s["heap_angle"]
        initial = np.maximum(floor, floor[0] + math.tan(math.radians(ang)) * x * L)
    else:
        initial = floor
    schedule = feed_schedule(cfg) if f.get("kind", "constant") != "constant" else None
    J = f["J1"] + f["J2"] if schedule is None else None
    area_to_heap = max(float(np.sum(heap_line - initial) * L / s["nx"]), 0.0)
    if r["duration"] is not None:
        duration = r["duration"]
        poured = duration * J if schedule is None else sum(schedule.total(0.0, duration))
    else:
        poured = area_to_heap + r["rise"] * L
        if schedule is None:
            duration = poured / J
        else:  # the time the schedule takes to pour it (a table that ends low: far longer)
            try:
                duration = schedule.time_to_pour(poured)
            except ParameterError:
                raise ConfigError(f"run.rise = {quote(r['rise'])}: the feed stops before "
                                  "the silo is filled that far; give run.duration or a feed "
                                  "that goes on") from None
    need = float(np.max(np.maximum(initial, floor[0] + slope * x * L))) + poured / L + 5.0
    return dict(floor=floor, initial=initial, duration=duration, poured=poured, need=need,
                area_to_heap=area_to_heap)


def available_memory():
    """Bytes of memory available to this process (MemAvailable, a cgroup limit), or None."""
    found = []
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    found.append(int(line.split()[1]) * 1024)
                    break
    except (OSError, ValueError, IndexError):
        pass
    if not found:
        try:
            found.append(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (AttributeError, ValueError, OSError):
            pass
    try:  # a container's limit (cgroup v2)
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit.isdigit():
            used = Path("/sys/fs/cgroup/memory.current").read_text().strip()
            found.append(max(int(limit) - int(used), 0))
    except (OSError, ValueError):
        pass
    return min(found) if found else None


def _steps(length, nx, J, cfl, gamma_dt, duration, fast=None):
    """Time steps of a run (config units: d, 1/gamma): duration / dt.

    Reference stepping: ``dt = min(cfl dx / v, gamma_dt / gamma, cfl dx / (gamma R))``
    with ``R ~ J / v`` the rolling layer at the pour point (``kernel.stable_dt``).
    Fast stepping (``fast = (fast_cfl, fast_uphill, cos2)``): the outflow and
    uphill limits of ``kernel.fast_dt``, ``min(fast_cfl dx, fast_uphill dx / (J
    cos2))``, times 0.75 (peaks of the surface halve some steps; measured mean
    steps 0.66-0.91 of the limit).
    """
    dx = length / nx
    if fast is not None:
        fast_cfl, fast_uphill, cos2 = fast
        dt = 0.75 * min(fast_cfl * dx, fast_uphill * dx / max(J * cos2, 1e-300))
    else:
        dt = min(cfl * dx, gamma_dt, cfl * dx / max(J, 1e-300))
    return duration / dt


def _fast(cfg):
    """The fast-stepping limits of a silo config (for :func:`_steps`), or None."""
    r = cfg["run"]
    if r.get("stepping") != "fast":
        return None
    m = cfg["mixture"]
    theta = math.radians(0.5 * (m["theta11"] + m["theta22"]))
    cos2 = 1.0 if cfg["silo"]["small_angle"] else math.cos(theta) ** 2
    return (r["fast_cfl"], r["fast_uphill"], cos2)


def _sizes(nx, ny, frames, vtk):
    cells = nx * ny
    frame = 7 * 8 * cells + 7 * 8 * nx + 4096          # 7 cell arrays + the surface line
    checkpoint = 3 * 8 * cells + 8 * 8 * nx + 4096     # vol1, vol2, tsum + the 1-D state
    memory = 10 * 8 * cells + 40 * 8 * nx + checkpoint + frame
    disk = checkpoint * 2 + ((frames + 1) * frame if vtk else 0)  # + a checkpoint's temp file
    return dict(nx=nx, ny=ny, cells=cells, memory_bytes=memory, frame_bytes=frame,
                checkpoint_bytes=checkpoint, frames=frames, disk_bytes=disk)


def estimate(cfg):
    """Resources of a resolved config, before anything is allocated (any kind of model)."""
    kind, _ = schema_of(cfg)
    return ESTIMATORS[kind](cfg)


def _estimate_silo(cfg):
    """Resources of a silo config, before anything is allocated.

    Returns a dict: ``nx``, ``ny``, ``cells`` (nx ny), ``steps`` (estimated
    time steps), ``memory_bytes`` (the deposit's float64 (ny, nx) arrays,
    ten counted for the working copies, plus a checkpoint and a frame),
    ``frame_bytes`` (one ParaView frame: 7 cell arrays and the surface
    line), ``checkpoint_bytes``, ``frames`` and ``disk_bytes`` (every frame
    when ``run.vtk``, plus the checkpoint).
    """
    s, r = cfg["silo"], cfg["run"]
    plan = _plan(cfg)
    out = _sizes(s["nx"], s["ny"], r["frames"], r["vtk"])
    # a frame: 7 float64 cell arrays (compressed, an upper bound), fewer and smaller on request
    arrays = 3 if r["fields"] == "lab" else 7
    width = 4 if r["precision"] == "float32" else 8
    frame = arrays * width * s["nx"] * s["ny"] + 7 * 8 * s["nx"] + 4096
    out["disk_bytes"] += (r["frames"] + 1) * (frame - out["frame_bytes"]) if r["vtk"] else 0
    out["frame_bytes"] = frame
    out["steps"] = int(math.ceil(_steps(s["length"], s["nx"], _peak_feed(cfg), r["cfl"],
                                        r["gamma_dt"], plan["duration"], _fast(cfg))))
    return out


def _gb(n):
    return f"{n / 1e9:.3g} GB"


def _check_steps(cfg, area):
    """Refuse a run of more than LIMITS['steps'] time steps, naming the key that made it long."""
    s, f, r = cfg["silo"], cfg["feed"], cfg["run"]
    L, nx, J = s["length"], s["nx"], _peak_feed(cfg)
    mean = (f["J1"] + f["J2"] if f.get("kind", "constant") == "constant"
            else sum(feed_schedule(cfg).mean()))

    def steps(L=L, nx=nx, J=J, cfl=r["cfl"], gamma_dt=r["gamma_dt"], rise=r["rise"],
              duration=r["duration"], fast=_fast(cfg)):
        # the peak feed J sets the step, the mean (scaled with it) the duration
        d = duration if duration is not None else (area + rise * L) / (mean * J / _peak_feed(cfg))
        return _steps(L, nx, J, cfl, gamma_dt, d, fast)

    total = steps()
    if total <= LIMITS["steps"]:
        return
    defaults = {k: SCHEMA["run"][k][1] for k in ("rise", "cfl", "gamma_dt")}
    # each suspect: the factor by which the steps would drop at the key's usual value
    blame = []
    if r["duration"] is not None:
        blame.append(("run.duration", total / steps(duration=None, rise=defaults["rise"])))
    else:
        blame.append(("run.rise", total / steps(rise=min(r["rise"], defaults["rise"]))))
    blame.append(("feed.J1" if f["J1"] >= f["J2"] else "feed.J2", total / steps(J=1.0)))
    blame.append(("silo.nx", total / steps(nx=min(nx, max(3, int(2 * L))))))
    blame.append(("run.cfl", total / steps(cfl=max(r["cfl"], defaults["cfl"]))))
    blame.append(("run.gamma_dt", total / steps(gamma_dt=max(r["gamma_dt"],
                                                              defaults["gamma_dt"]))))
    fast = _fast(cfg)
    if fast is not None:
        for i, name in ((0, "fast_cfl"), (1, "fast_uphill")):
            usual = list(fast)
            usual[i] = max(fast[i], SCHEMA["run"][name][1])
            blame.append((f"run.{name}", total / steps(fast=tuple(usual))))
    key = max(blame, key=lambda kv: kv[1])[0]
    section, name = key.split(".")
    raise ConfigError(f"{key} = {quote(cfg[section][name])}: the run would take about "
                      f"{total:.3g} time steps, more than the limit of {LIMITS['steps']:.3g} "
                      "(lower run.rise or run.duration, or coarsen silo.nx)")


def _check_memory(cfg, ny, ny_key, lower=False):
    """Refuse a deposit that does not fit in the available memory (``lower``: ny a lower bound)."""
    s, r = cfg["silo"], cfg["run"]
    nx = s["nx"]
    need = _sizes(nx, ny, r["frames"], r["vtk"])["memory_bytes"]
    avail = available_memory()
    if avail is None or need <= avail:
        return
    height = s["height"] if s["height"] is not None else ny / 2.0
    # the finer direction (cells per grain size) is the one that is too large
    key = "silo.nx" if nx / s["length"] > ny / max(height, 1e-300) else ny_key
    section, name = key.split(".")
    raise ConfigError(f"{key} = {quote(cfg[section][name])}: {nx} x {ny} deposit cells need "
                      f"{'at least' if lower else 'about'} {_gb(need)} of memory, this machine has {_gb(avail)} available")


def _resolve_silo(cfg, base_dir=None):
    s, f, r = cfg["silo"], cfg["feed"], cfg["run"]
    lim = LIMITS
    checks = [("silo.length", 0 < s["length"] <= lim["length"],
               f"must lie in (0, {lim['length']:g}] grain sizes"),
              ("silo.nx", 3 <= s["nx"] <= lim["cells_1d"],
               f"must lie in [3, {lim['cells_1d']}]"),
              ("silo.surface_layer", 0 < s["surface_layer"] <= lim["surface_layer"],
               f"must lie in (0, {lim['surface_layer']:g}] grain sizes"),
              ("silo.initial", s["initial"] in ("empty", "heap"), "must be 'empty' or 'heap'"),
              ("feed.J1", f["J1"] >= 0, "must be >= 0"), ("feed.J2", f["J2"] >= 0, "must be >= 0"),
              ("feed.J1", f["J1"] <= lim["influx"], f"must be <= {lim['influx']:g} v d"),
              ("feed.J2", f["J2"] <= lim["influx"], f"must be <= {lim['influx']:g} v d"),
              ("run.rise", r["rise"] > 0, "must be > 0"),
              ("run.rise", r["rise"] <= lim["rise"], f"must be <= {lim['rise']:g} grain sizes"),
              ("run.frames", 1 <= r["frames"] <= lim["frames"],
               f"must lie in [1, {lim['frames']}]"),
              ("run.checkpoint_seconds", 0 <= r["checkpoint_seconds"] <= lim["checkpoint_seconds"],
               f"must lie in [0, {lim['checkpoint_seconds']:g}]"),
              ("run.cfl", 0 < r["cfl"] <= 0.5, "must lie in (0, 0.5]"),
              ("run.gamma_dt", 0 < r["gamma_dt"] <= 0.5, "must lie in (0, 0.5]"),
              ("run.backend", r["backend"] in ("numba", "fipy"), "must be 'numba' or 'fipy'"),
              ("run.stepping", r["stepping"] in ("fast", "reference"),
               "must be 'fast' or 'reference'"),
              ("run.fast_cfl", 0 < r["fast_cfl"] <= 1, "must lie in (0, 1]"),
              ("run.fast_uphill", 0 < r["fast_uphill"] <= 1, "must lie in (0, 1]"),
              ("run.output", r["output"] in ("vtk", "xdmf"), "must be 'vtk' or 'xdmf'"),
              ("run.precision", r["precision"] in ("float64", "float32"),
               "must be 'float64' or 'float32'"),
              ("run.fields", r["fields"] in ("all", "lab"), "must be 'all' or 'lab'")]
    for key, ok, why in checks:
        if not ok:
            section, name = key.split(".")
            raise ConfigError(f"{key} = {quote(cfg[section][name])}: {why}")
    schedule = _check_feed(cfg)
    J = sum(schedule.mean()) if schedule is not None else f["J1"] + f["J2"]
    if f["kind"] != "constant" and J < lim["min_influx"]:
        raise ConfigError(f"feed.kind = {quote(f['kind'])}: the mean feed {J:.3g} must be >= "
                          f"{lim['min_influx']:g} v d (the fill would never end)")
    if J < lim["min_influx"]:
        key = "feed.J1" if f["J1"] > f["J2"] else "feed.J2"
        raise ConfigError(f"{key} = {quote(f[key[5:]])}: J1 + J2 = {J:.3g} must be >= "
                          f"{lim['min_influx']:g} v d (the fill would never end)")
    if s["heap_angle"] is not None and not 0 < s["heap_angle"] < 90:
        raise ConfigError(f"silo.heap_angle = {quote(s['heap_angle'])}: degrees in (0, 90)")
    if r["duration"] is not None and not 0 < r["duration"] <= lim["duration"]:
        raise ConfigError(f"run.duration = {quote(r['duration'])}: must lie in "
                          f"(0, {lim['duration']:g}] (1/gamma)")
    if s["height"] is not None and not 0 < s["height"] <= lim["height"]:
        raise ConfigError(f"silo.height = {quote(s['height'])}: must lie in "
                          f"(0, {lim['height']:g}] grain sizes")
    if s["ny"] is not None and not 1 <= s["ny"] <= lim["cells_1d"]:
        raise ConfigError(f"silo.ny = {quote(s['ny'])}: must lie in [1, {lim['cells_1d']}]")
    # the geometry file: found, a small regular file, a valid floor (a few points only)
    path, stored = _geometry_source(s["geometry"], base_dir)
    _floor_points(path, s["geometry"])
    s["geometry"] = stored
    # before any array of nx: lower bounds of the steps (no heap area) and of the rows
    _check_steps(cfg, 0.0)
    poured_lb = r["duration"] * J if r["duration"] is not None else r["rise"] * s["length"]
    ny_key = _rows_key(cfg, poured_lb)
    ny_lb = (s["ny"] if s["ny"] is not None else
             int(math.ceil(2 * (s["height"] if s["height"] is not None
                                else poured_lb / s["length"] + 5.0))))
    _check_memory(cfg, max(ny_lb, 1), ny_key, lower=s["ny"] is None and s["height"] is None)
    plan = _plan(cfg)
    _check_steps(cfg, plan["area_to_heap"])
    if s["height"] is None:
        height = float(math.ceil(plan["need"]))
        if height > lim["height"]:
            key = _height_key(cfg, plan["poured"])
            section, name = key.split(".")
            raise ConfigError(f"{key} = {quote(cfg[section][name])}: the deposit would be "
                              f"{height:.3g} grain sizes high, more than {lim['height']:g}")
        s["height"] = height
    elif s["height"] < plan["need"]:
        raise ConfigError(f"silo.height = {quote(s['height'])}: the fill needs about "
                          f"{math.ceil(plan['need'])} grain sizes (poured {plan['poured']:.4g} "
                          f"over L = {s['length']:g} plus the slope); raise it or lower run.rise")
    if s["ny"] is None:
        ny = int(math.ceil(2 * s["height"]))
        if ny > lim["cells_1d"]:
            key = ny_key
            section, name = key.split(".")
            raise ConfigError(f"{key} = {quote(cfg[section][name])}: the deposit would need "
                              f"{ny} cell rows, more than {lim['cells_1d']}")
        _check_memory(cfg, ny, ny_key)
        s["ny"] = ny
    else:
        _check_memory(cfg, s["ny"], ny_key)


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
    """A :class:`Silo` from a resolved config, and the run plan (model units)."""
    from .silo import Silo
    m, s, r = cfg["mixture"], cfg["silo"], cfg["run"]
    mix = mixture_from_config(m)
    d = mix.grain_size
    plan = _plan(cfg)
    initial = "heap" if s["initial"] == "heap" else "empty"
    silo = Silo(mix, s["length"] * d, s["nx"], s["height"] * d, s["ny"],
                feed=feed_schedule(cfg, flux=mix.v * d, time=1.0 / mix.gamma), initial=initial,
                heap_angle=s["heap_angle"], surface_layer=s["surface_layer"] * d,
                small_angle=s["small_angle"], floor=plan["floor"] * d, backend=r["backend"],
                cfl=r["cfl"], gamma_dt=r["gamma_dt"], stepping=r["stepping"],
                fast_cfl=r["fast_cfl"], fast_uphill=r["fast_uphill"])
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


def _lab_value(value):
    """A physical value of a comment: ``2``, or ``[0, 1.5, 3]`` for a list key (feed.times)."""
    if isinstance(value, list):
        return "[" + ", ".join(f"{x:.6g}" for x in value) + "]"
    return f"{value:.6g}"


def to_toml(cfg, comments=True):
    """A resolved config as TOML text (units as comments).

    A config that used physical units keeps its ``[units]`` table (the exact
    scales), its values in grain units, and, in comments, the same values in
    SI units: both forms, and reading it back gives the same run.
    """
    from . import units
    lines = []
    physical = {}
    if "units" in cfg:
        record = units.record_of(cfg)
        physical = units.physical_values(record, cfg, lists=True)  # feed.times ... too
        if comments:
            lines += units.annotate(record) + [""]
    _, schema = schema_of(cfg)
    for section, keys in schema.items():
        lines.append(f"[{section}]")
        for key, (_, _, help_text) in keys.items():
            value = cfg[section].get(key)
            if value is None:
                if comments:
                    lines.append(f"# {key} =   # {help_text}")
                continue
            phys = physical.get(f"{section}.{key}")
            lab = f" (= {_lab_value(phys['value'])} {phys['unit']})" if phys else ""
            tail = f"  # {help_text}{lab}" if comments else ""
            lines.append(f"{key} = {_toml_value(value)}{tail}")
        lines.append("")
    if "units" in cfg:
        lines.append("[units]  # the physical scales (SI), exactly")
        lines += [f"{k} = {_toml_value(v)}" for k, v in cfg["units"].items()] + [""]
    return "\n".join(lines)


def config_hash(cfg):
    """A short, stable id of a resolved config (the physics and the schedule)."""
    text = json.dumps(cfg, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def example_toml(kind="silo"):
    """An annotated example config of a kind of model (its default, every key shown)."""
    if kind not in SCHEMAS:
        raise ConfigError(f"kind = {quote(kind)}: one of {', '.join(SCHEMAS)}")
    cfg = resolve({} if kind == "silo" else {kind: {}})
    head = ("# fipy_granular run configuration (TOML).\n"
            "# Lengths in grain sizes d = v/gamma, times in 1/gamma, rates in units of gamma,\n"
            "# influxes in v d.  Keys left out take the defaults shown here; the [mixture]\n"
            "# keys default to the preset's values.  `fipy-granular presets` lists presets.\n\n")
    return head + to_toml(cfg)


# ---------------------------------------------------------------- the rotating drum
_RUN_COMMON = {k: SCHEMA["run"][k] for k in ("duration", "frames", "vtk", "pictures",
                                            "checkpoint_seconds", "cfl", "gamma_dt")}

DRUM_SCHEMA = {
    "mixture": SCHEMA["mixture"],
    "drum": {
        "radius": (float, 50.0, "grain sizes: radius R of the disk, in (4, 1e4]"),
        "fill": (float, 0.5, "area fraction of the disk holding grains, in [0.05, 0.95]"),
        "omega": (float, 0.002, "units of gamma: angular speed (counter-clockwise), in (0, 1]"),
        "n": (int, None, "surface cells along the free surface (default 2 radius: cells of "
                         "about one grain); the bed's polar grid has n/2 rings"),
        "surface_layer": (float, None, "grain sizes: static surface layer the exchange sees "
                                       "(default 1)"),
        "initial": (float, 0.5, "phi_1 of the bed at t = 0, in [0, 1]"),
    },
    "run": {
        "rotations": (float, 5.0, "rotations of the drum to run (from t = 0), in (0, 1e5]"),
        **_RUN_COMMON,
    },
}
DRUM_SCHEMA["run"]["cfl"] = (float, 0.2, "convection CFL number v dt/ds, in (0, 0.5]")
DRUM_SCHEMA["run"]["gamma_dt"] = (float, 0.1, "largest gamma dt, in (0, 0.5]")
DRUM_SCHEMA["run"]["duration"] = (float, None, "1/gamma: simulated time to run (overrides "
                                               "rotations)")


def _drum_sizes(cfg):
    d, r = cfg["drum"], cfg["run"]
    n = d["n"] if d["n"] is not None else 2 * int(math.ceil(d["radius"]))
    n_rho = max(n // 2, 1)
    n_phi = int(math.ceil(2 * math.pi * d["radius"] / (2 * d["radius"] / n)))
    cells = n_rho * n_phi
    frame = 4 * 8 * cells + 8 * 8 * n + 4096
    checkpoint = 2 * 8 * cells + 6 * 8 * n + 4096
    memory = 12 * 8 * cells + 40 * 8 * n + frame + checkpoint
    return dict(n=n, n_rho=n_rho, n_phi=n_phi, cells=cells, memory_bytes=memory,
                frame_bytes=frame, checkpoint_bytes=checkpoint, frames=r["frames"],
                disk_bytes=2 * checkpoint + ((r["frames"] + 1) * frame if r["vtk"] else 0))


def _drum_duration(cfg):
    """The drum's run time in 1/gamma: run.duration, else run.rotations turns."""
    r = cfg["run"]
    return r["duration"] if r["duration"] is not None else \
        r["rotations"] * 2 * math.pi / cfg["drum"]["omega"]


def _estimate_drum(cfg):
    out = _drum_sizes(cfg)
    d, r = cfg["drum"], cfg["run"]
    ds = 2 * d["radius"] / out["n"]
    dt = min(r["cfl"] * ds, r["gamma_dt"], 2 * math.pi / out["n_phi"] / d["omega"])
    out["steps"] = int(math.ceil(_drum_duration(cfg) / dt))
    return out


def _resolve_drum(cfg, base_dir=None):
    d, r = cfg["drum"], cfg["run"]
    checks = [("drum.radius", 4 < d["radius"] <= 1e4, "must lie in (4, 1e4] grain sizes"),
              ("drum.fill", 0.05 <= d["fill"] <= 0.95, "must lie in [0.05, 0.95]"),
              ("drum.omega", 0 < d["omega"] <= 1.0, "must lie in (0, 1] (units of gamma)"),
              ("drum.n", d["n"] is None or 8 <= d["n"] <= 10**6, "must lie in [8, 1e6]"),
              ("drum.surface_layer", d["surface_layer"] is None
               or 0 < d["surface_layer"] <= LIMITS["surface_layer"],
               f"must lie in (0, {LIMITS['surface_layer']:g}] grain sizes"),
              ("drum.initial", 0 <= d["initial"] <= 1, "must lie in [0, 1]"),
              ("run.rotations", 0 < r["rotations"] <= 1e5, "must lie in (0, 1e5]"),
              ("run.duration", r["duration"] is None or 0 < r["duration"] <= LIMITS["duration"],
               f"must lie in (0, {LIMITS['duration']:g}] (1/gamma)")]
    _common_run_checks(cfg, checks)
    est = _estimate_drum(cfg)
    avail = available_memory()
    if avail is not None and est["memory_bytes"] > avail:
        key = "drum.n" if d["n"] is not None else "drum.radius"
        raise ConfigError(f"{key} = {quote(d[key[5:]])}: {est['n_rho']} x {est['n_phi']} bed "
                          f"cells need about {_gb(est['memory_bytes'])} of memory, this machine "
                          f"has {_gb(avail)} available")
    if est["steps"] > LIMITS["steps"]:
        key = "run.duration" if r["duration"] is not None else "run.rotations"
        raise ConfigError(f"{key} = {quote(r[key[4:]])}: about {est['steps']:.3g} time steps, "
                          f"more than {LIMITS['steps']:g}; fewer rotations or a coarser drum.n")


def _common_run_checks(cfg, checks):
    """The checks of the keys every kind shares ([run] frames, cadences, step control)."""
    r = cfg["run"]
    checks = list(checks) + [
        ("run.frames", 1 <= r["frames"] <= LIMITS["frames"], f"must lie in [1, {LIMITS['frames']}]"),
        ("run.checkpoint_seconds", 0 <= r["checkpoint_seconds"] <= LIMITS["checkpoint_seconds"],
         f"must lie in [0, {LIMITS['checkpoint_seconds']:g}]"),
        ("run.cfl", 0 < r["cfl"] <= 0.5, "must lie in (0, 0.5]"),
        ("run.gamma_dt", 0 < r["gamma_dt"] <= 0.5, "must lie in (0, 0.5]")]
    for key, ok, why in checks:
        if not ok:
            section, name = key.split(".")
            raise ConfigError(f"{key} = {quote(cfg[section][name])}: {why}")


def build_drum(cfg):
    """A :class:`~fipy_granular.drum.Drum` from a resolved config, and the run plan."""
    from .drum import Drum
    mix = mixture_from_config(cfg["mixture"])
    d, r = cfg["drum"], cfg["run"]
    g, length = mix.gamma, mix.grain_size
    model = Drum(mix, d["radius"] * length, fill=d["fill"], omega=d["omega"] * g, n=d["n"],
                 surface_layer=None if d["surface_layer"] is None else d["surface_layer"] * length,
                 initial=d["initial"], cfl=r["cfl"], gamma_dt=r["gamma_dt"])
    until = _drum_duration(cfg) / g
    return model, dict(until=until, every=until / r["frames"], grain_size=length, gamma=g)


# ---------------------------------------------------------------- the cylindrical silo
_CYL = {
    "cylinder": {
        "radius": (float, 100.0, "grain sizes: wall radius r_w"),
        "spout_radius": (float, 2.0, "grain sizes: spout radius r_s (the feed enters at r_s; "
                                     "R ~ 1/r diverges at the axis), 0 < r_s < radius"),
        "nr": (int, 200, "rings of [r_s, r_w], 3 or more"),
        "height": (float, None, "grain sizes: height kept as the deposit (default: enough)"),
        "nz": (int, None, "cell rows of the deposit (default: 2 per grain size)"),
        "geometry": (str, "rectangle", "floor: a file of meshes/ read with x/L = (r_w - r) / "
                                       "(r_w - r_s) (wall at x = 0, spout at x = L as in "
                                       "the 2-D cell), so 'hopper' is a conical bottom"),
        "initial": (str, "empty", "'empty' or 'heap' (a cone at heap_angle from the wall's "
                                  "foot up to the spout)"),
        "heap_angle": (float, None, "degrees: angle of the initial cone (default: mean repose)"),
        "surface_layer": (float, 1.0, "grain sizes: static surface layer the exchange sees"),
        "small_angle": (bool, False, "true: theta = -dh/dr; false: arctan"),
    },
    "feed": {
        "Q1": (float, None, "v d^2 (volume per unit time): feed of species 1 through the "
                            "spout; default pi r_s (one grain layer per unit rim length)"),
        "Q2": (float, None, "v d^2: feed of species 2; Q1 + Q2 > 0"),
    },
}
CYLINDER_SCHEMA = {"mixture": SCHEMA["mixture"], "cylinder": _CYL["cylinder"],
                   "feed": _CYL["feed"],
                   "run": {k: v for k, v in SCHEMA["run"].items()
                           if k not in ("output", "precision", "fields")}}


def _estimate_cylinder(cfg):
    from .cylinder import plan
    c, r = cfg["cylinder"], cfg["run"]
    out = _sizes(c["nr"], c["nz"], r["frames"], r["vtk"])
    out["nr"], out["nz"] = out.pop("nx"), out.pop("ny")
    p = plan(cfg)
    dr = (c["radius"] - c["spout_radius"]) / c["nr"]
    R_s = sum(p["feed"]) / (2 * math.pi * c["spout_radius"])  # rolling thickness at the spout
    if r["stepping"] == "fast":  # surface.cylindrical.fast_dt, with _steps' 0.75 of the limit
        rs = c["spout_radius"]
        outflow = 2 * (rs + dr) / (2 * rs + dr)  # the spout ring's outer face over its area
        m = cfg["mixture"]
        theta = math.radians(0.5 * (m["theta11"] + m["theta22"]))
        cos2 = 1.0 if c["small_angle"] else math.cos(theta) ** 2
        dt = 0.75 * min(r["fast_cfl"] * dr / outflow,
                        r["fast_uphill"] * dr / max(R_s * cos2, 1e-300))
    else:
        dt = min(r["cfl"] * dr, r["gamma_dt"], r["cfl"] * dr / max(R_s, 1e-300))
    out["steps"] = int(math.ceil(p["duration"] / dt))
    return out


def _resolve_cylinder(cfg, base_dir=None):
    from .cylinder import plan
    c, f, r = cfg["cylinder"], cfg["feed"], cfg["run"]
    lim = LIMITS
    checks = [("cylinder.radius", 0 < c["radius"] <= lim["length"],
               f"must lie in (0, {lim['length']:g}] grain sizes"),
              ("cylinder.spout_radius", 0 < c["spout_radius"] < c["radius"],
               "must lie in (0, radius) grain sizes"),
              ("cylinder.nr", 3 <= c["nr"] <= lim["cells_1d"], f"must lie in [3, {lim['cells_1d']}]"),
              ("cylinder.nz", c["nz"] is None or 1 <= c["nz"] <= lim["cells_1d"],
               f"must lie in [1, {lim['cells_1d']}]"),
              ("cylinder.height", c["height"] is None or 0 < c["height"] <= lim["height"],
               f"must lie in (0, {lim['height']:g}] grain sizes"),
              ("cylinder.surface_layer", 0 < c["surface_layer"] <= lim["surface_layer"],
               f"must lie in (0, {lim['surface_layer']:g}] grain sizes"),
              ("cylinder.initial", c["initial"] in ("empty", "heap"), "must be 'empty' or 'heap'"),
              ("cylinder.heap_angle", c["heap_angle"] is None or 0 < c["heap_angle"] < 90,
               "degrees in (0, 90)"),
              ("feed.Q1", f["Q1"] is None or 0 <= f["Q1"] <= 1e9, "must lie in [0, 1e9] v d^2"),
              ("feed.Q2", f["Q2"] is None or 0 <= f["Q2"] <= 1e9, "must lie in [0, 1e9] v d^2"),
              ("run.rise", 0 < r["rise"] <= lim["rise"], f"must lie in (0, {lim['rise']:g}]"),
              ("run.duration", r["duration"] is None or 0 < r["duration"] <= lim["duration"],
               f"must lie in (0, {lim['duration']:g}] (1/gamma)"),
              ("run.backend", r["backend"] in ("numba", "fipy"), "must be 'numba' or 'fipy'"),
              ("run.stepping", r["stepping"] in ("fast", "reference"),
               "must be 'fast' or 'reference'"),
              ("run.fast_cfl", 0 < r["fast_cfl"] <= 1, "must lie in (0, 1]"),
              ("run.fast_uphill", 0 < r["fast_uphill"] <= 1, "must lie in (0, 1]")]
    _common_run_checks(cfg, checks)
    for key in ("Q1", "Q2"):  # default: one grain layer per unit length of the spout's rim
        f[key] = math.pi * c["spout_radius"] if f[key] is None else f[key]
    if f["Q1"] + f["Q2"] < lim["min_influx"]:
        raise ConfigError(f"feed.Q1 = {quote(f['Q1'])}: Q1 + Q2 must be >= "
                          f"{lim['min_influx']:g} v d^2 (the fill would never end)")
    path, stored = _geometry_source(c["geometry"], base_dir, key="cylinder.geometry")
    _floor_points(path, c["geometry"])
    c["geometry"] = stored
    p = plan(cfg, base_dir)
    if c["height"] is None:
        c["height"] = float(math.ceil(p["need"]))
    elif c["height"] < p["need"]:
        raise ConfigError(f"cylinder.height = {quote(c['height'])}: the fill needs about "
                          f"{math.ceil(p['need'])} grain sizes; raise it or lower run.rise")
    if c["nz"] is None:
        c["nz"] = int(math.ceil(2 * c["height"]))
    est = _estimate_cylinder(cfg)
    avail = available_memory()
    if avail is not None and est["memory_bytes"] > avail:
        key = "cylinder.nr" if c["nr"] > c["nz"] else "cylinder.nz"
        raise ConfigError(f"{key} = {quote(c[key[9:]])}: {c['nr']} x {c['nz']} deposit cells "
                          f"need about {_gb(est['memory_bytes'])} of memory, this machine has "
                          f"{_gb(avail)} available")
    if est["steps"] > lim["steps"]:
        key = "run.duration" if r["duration"] is not None else "run.rise"
        raise ConfigError(f"{key} = {quote(r[key[4:]])}: about {est['steps']:.3g} time steps, "
                          f"more than {lim['steps']:g}")


#: the schema of each kind of model, by its geometry section
SCHEMAS = {"silo": SCHEMA, "drum": DRUM_SCHEMA, "cylinder": CYLINDER_SCHEMA}

#: the resolver of each kind: fills the defaults that depend on other keys, checks sizes
RESOLVERS = {"silo": _resolve_silo, "drum": _resolve_drum, "cylinder": _resolve_cylinder}

#: the resource estimate of each kind (before anything is allocated)
ESTIMATORS = {"silo": _estimate_silo, "drum": _estimate_drum,
              "cylinder": _estimate_cylinder}
