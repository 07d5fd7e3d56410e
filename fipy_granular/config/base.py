"""The floor of the configs: limits, types, names in messages, resources.

What every config section and every geometry's schema uses: :data:`LIMITS`
(the caps checked before anything is allocated), :func:`check_type` (a
value of a key against its type), :func:`check_all` (a list of checks, one
line naming the first key that fails), :func:`name` and :func:`suggest` (keys
in messages), :func:`available_memory`, :func:`check_memory` (the one memory check
of the configs and the models), :func:`column_sizes` (the bytes of a column
deposit's arrays, frames and checkpoints), :class:`Range` (a key's range: the one rule of
a config's resolver and a model's constructor) and the ranges of the silos' keys.  A schema
is ``section ->
key -> (type, default, help[, unit kind])``; the optional fourth entry is the
kind of a dimensional key (:mod:`.units`: ``"length"``, ``"time"``...).
"""

import difflib
import math
import os
import re
from pathlib import Path

from ..errors import ConfigError, ParameterError, check_count, check_finite, quote

__all__ = ["LIMITS", "shown", "check_type", "check_all", "name", "suggest",
           "available_memory", "check_memory", "column_sizes", "gb", "size", "Range",
           "LENGTH", "HEIGHT", "SURFACE_LAYER", "SLOPE_CELLS", "ROWS", "INFLUX", "MIN_INFLUX",
           "FEED3D", "MIN_FEED3D", "DURATION", "RISE", "check_feed_rates"]


#: Caps of the config (checked by the resolvers before anything is allocated).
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


def _number(x):
    return str(x) if isinstance(x, int) else f"{x:g}"


#: the kinds of a dimensional range: the symbol of the configs' unit and its value in a
#: model's units (the mixture's: d = v / gamma, eq. gamma)
_KINDS = {"length": ("d", lambda m: m.grain_size),
          "flow2d": ("v d", lambda m: m.v * m.grain_size),
          "flow3d": ("v d^2", lambda m: m.v * m.grain_size ** 2),
          "rate": ("gamma", lambda m: m.gamma),
          "time": ("1/gamma", lambda m: 1.0 / m.gamma)}


class Range:
    """The range of a key in the configs' units (grain sizes, v d, 1/gamma...): one rule for
    a config's resolver and a model's constructor (the Python API checks what the configs do).

    Parameters
    ----------
    low, high : int or float
        The bounds (``high`` None: no upper bound); ``high`` is inclusive, ``low`` too
        unless ``low_open``.
    unit : str
        The unit as a config's message says it ("grain sizes", "v d").
    kind : {None, "length", "flow2d", "flow3d", "rate", "time"}
        What a model's value is (:meth:`check` divides it by the mixture's unit of that
        kind); None: a pure number, the same in both.
    note : str
        Why, shown after the range.
    count : bool
        An integer (a number of cells): :func:`~fipy_granular.errors.check_count` first.

    A config's resolver puts :meth:`entry` in its :func:`check_all` list (or tests
    :meth:`holds` and says :meth:`text`): ``silo.length = 0.5: must lie in [1, 1e+06]
    grain sizes (...)``; a constructor calls :meth:`check` on its argument in the
    mixture's units: ``length = 0.75: must lie in [1.5, 1.5e+06], i.e. [1, 1e+06] d with
    d = 1.5 (...)`` (a :class:`ParameterError` naming the argument).
    """

    def __init__(self, low, high=None, unit="", kind=None, low_open=False, note="",
                 count=False):
        self.low, self.high, self.unit, self.kind = low, high, unit, kind
        self.low_open, self.note, self.count = low_open, note, count

    def holds(self, value):
        """Whether ``value`` (the configs' units) lies in the range."""
        low = value > self.low if self.low_open else value >= self.low
        return bool(low and (self.high is None or value <= self.high))

    def _interval(self, scale=1.0):
        low = self.low if scale == 1.0 else self.low * scale
        if self.high is None:
            return f"{'>' if self.low_open else '>='} {_number(low)}"
        high = self.high if scale == 1.0 else self.high * scale
        return f"{'(' if self.low_open else '['}{_number(low)}, {_number(high)}]"

    def _verb(self):
        return "must be" if self.high is None else "must lie in"

    def text(self, note=None):
        """What a config's message says: ``must lie in [1, 1e+06] grain sizes (note)``."""
        note = self.note if note is None else note
        return (f"{self._verb()} {self._interval()}{' ' + self.unit if self.unit else ''}"
                f"{f' ({note})' if note else ''}")

    def entry(self, key, value, note=None):
        """``(key, ok, why)`` of a config's :func:`check_all` list."""
        return key, self.holds(value), self.text(note)

    def check(self, name, value, mixture=None, shown=None, what=""):
        """``value`` (a model's, in the units of ``mixture``) as a number, if it lies in the
        range once divided by the mixture's unit of :attr:`kind` (rounded to 12 digits, so
        a config's value multiplied by it and divided again keeps its verdict); else a
        one-line :class:`ParameterError` ``name = shown: what must lie in ...``."""
        value = check_count(name, value, self.low) if self.count else check_finite(name, value)
        scale = 1.0 if self.kind is None else float(_KINDS[self.kind][1](mixture))
        inner = value if scale == 1.0 else float(f"{value / scale:.12g}")
        if self.holds(inner):
            return value
        why = f"{self._verb()} {self._interval(scale)}"
        if self.kind is not None:
            symbol = _KINDS[self.kind][0]
            why += f", i.e. {self._interval()} {symbol} with {symbol} = {scale:.6g}"
        raise ParameterError(f"{name} = {quote(value if shown is None else shown)}: {what}{why}"
                             f"{f' ({self.note})' if self.note else ''}")


#: the ranges of the silos' keys (2-D cell and cylinder; the drum's are in its sizes module),
#: in the configs' units: the resolvers' rules and the constructors'
LENGTH = Range(1, LIMITS["length"], "grain sizes", "length",
               note="a silo of less than a grain is none")  # the 2-D width, the cylinder's radius
HEIGHT = Range(0, LIMITS["height"], "grain sizes", "length", low_open=True)
SURFACE_LAYER = Range(0, LIMITS["surface_layer"], "grain sizes", "length", low_open=True)
SLOPE_CELLS = Range(3, LIMITS["cells_1d"], count=True)   # nx, nr
ROWS = Range(1, LIMITS["cells_1d"], count=True)          # ny, nz
INFLUX = Range(0, LIMITS["influx"], "v d", "flow2d")     # each of J1, J2 (a table's rows)
MIN_INFLUX = Range(LIMITS["min_influx"], None, "v d", "flow2d",
                   note="the fill would never end")     # J1 + J2 (a schedule's mean)
FEED3D = Range(0, 1e9, "v d^2", "flow3d")                # each of the cylinder's Q1, Q2
MIN_FEED3D = Range(LIMITS["min_influx"], None, "v d^2", "flow3d",
                   note="the fill would never end")     # Q1 + Q2
#: run.duration (and a model's run(until) from its time): from 1e-300 / gamma, below which
#: the step arithmetic underflows (5e-324 divided by zero in the compiled loop)
DURATION = Range(1e-300, LIMITS["duration"], "(1/gamma)", "time")
RISE = Range(0, LIMITS["rise"], "grain sizes", "length", low_open=True)   # run.rise


def check_feed_rates(feed, schedule, mixture):
    """A 2-D feed schedule (:mod:`fipy_granular.physics.feed`) of a model, in the mixture's
    units, against the configs' rules: each influx it names (``J1``, ``J2``, a table's
    rows) in :data:`INFLUX`, its mean ``J1 + J2`` in :data:`MIN_INFLUX`.  Returns the
    schedule; a one-line :class:`ParameterError` (``feed J1 = ...``, ``feed = ...``)."""
    spec = schedule.to_dict()
    for key in ("J1", "J2"):
        if key in spec:
            INFLUX.check(f"feed {key}", spec[key], mixture)
        for k, j in enumerate(spec.get(f"{key}s", ())):
            INFLUX.check(f"feed {key}s[{k}]", j, mixture)
    J = sum(float(j) for j in schedule.mean())
    MIN_INFLUX.check("feed", J, mixture, shown=feed, what=f"the mean J1 + J2 = {J:.3g} ")
    return schedule


_PLAIN_NAME = re.compile(r"[A-Za-z0-9_.-]{1,40}")


def name(word):
    """A key or section name as shown in a message: plain names as they are, others quoted."""
    return word if isinstance(word, str) and _PLAIN_NAME.fullmatch(word) else quote(word)


# Words a user reaches for that the config spells otherwise (the 2-D cell's width is
# ``length``, L in the paper); offered only where the key they stand for exists.
_SYNONYMS = {"width": "length"}


def suggest(word, options):
    """``" (did you mean 'key'?)"`` for the option closest to ``word`` (or its synonym), or ""."""
    if not isinstance(word, str) or len(word) > 100:
        return ""
    options = list(options)
    aliases = {alias: key for alias, key in _SYNONYMS.items() if key in options}
    close = difflib.get_close_matches(word, options + list(aliases), n=1, cutoff=0.5)
    return f" (did you mean {aliases.get(close[0], close[0])!r}?)" if close else ""


def shown(value):
    """A config value as a message shows it: in TOML's spelling where Python's differs
    (``true``/``false``; dates and times as TOML writes them, ``1979-05-27``,
    ``07:32:00``, ``1979-05-27T07:32:00+00:00``; also inside lists), else
    :func:`~fipy_granular.errors.quote`."""
    import datetime

    def differs(v):
        return isinstance(v, (bool, datetime.date, datetime.time))

    def toml(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (datetime.date, datetime.time)):  # a datetime is a date too
            return v.isoformat()
        if isinstance(v, list):
            return "[" + ", ".join(toml(x) for x in v) + "]"
        return repr(v)
    if differs(value) or (isinstance(value, list) and len(value) <= 100
                          and any(differs(v) for v in value)):
        return quote(_Shown(toml(value)))
    return quote(value)


class _Shown(str):
    def __repr__(self):
        return str(self)


def check_type(where, value, kind):
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {shown(value)}: must be true or false")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} = {shown(value)}: must be an integer")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} = {shown(value)}: must be a number")
        try:
            value = float(value)
        except OverflowError:
            raise ConfigError(f"{where} = {shown(value)}: must be finite") from None
        if not math.isfinite(value):
            raise ConfigError(f"{where} = {shown(value)}: must be finite")
        return value
    if kind is list:
        if not isinstance(value, list) or not 1 <= len(value) <= 10000:
            raise ConfigError(f"{where} = {shown(value)}: must be a list of 1 to 10000 numbers")
        return [check_type(f"{where}[{k}]", v, float) for k, v in enumerate(value)]
    if not isinstance(value, str):
        raise ConfigError(f"{where} = {shown(value)}: must be a string")
    return value


def check_all(cfg, checks):
    """``checks``: ``[(key, ok, why)]``; the first that fails is a ConfigError naming the key."""
    for key, ok, why in checks:
        if not ok:
            section, field = key.split(".")
            raise ConfigError(f"{key} = {shown(cfg[section][field])}: {why}")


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


def columns_lead(nx, ny):
    """Whether a deposit of ``nx`` columns and ``ny`` rows too large for the memory is the
    columns' doing: the direction with more cells is named (a tie: the columns), by a
    config's refusal and a model's alike (rows past the cell budget are coarser than the
    columns: numerics.state.default_rows)."""
    return nx >= ny


def check_memory(need, key, value, what, lower=False, error=ParameterError, hint=""):
    """Refuse arrays of ``need`` bytes that do not fit in :func:`available_memory`.

    The one check of a config's resolver (``error=ConfigError``, ``key`` dotted) and of
    a model's constructor (a ParameterError naming its argument): one line naming
    ``key = value``, ``what`` is being allocated ("200 x 400 deposit cells"), the bytes
    needed (``lower``: at least) and those available, then ``hint`` (the way out a
    config has, e.g. "; or coarser cells: ...").  Nothing is refused when the
    available memory cannot be read.
    """
    avail = available_memory()
    if avail is None or need <= avail:
        return
    raise error(f"{key} = {quote(value)}: {what} need {'at least' if lower else 'about'} "
                f"{gb(need)} of memory, this machine has {gb(avail)} available{hint}")


def column_sizes(nx, ny, frames, vtk):
    cells = nx * ny
    frame = 7 * 8 * cells + 7 * 8 * nx + 4096          # 7 cell arrays + the surface line
    checkpoint = 3 * 8 * cells + 8 * 8 * nx + 4096     # vol1, vol2, tsum + the 1-D state
    memory = 10 * 8 * cells + 40 * 8 * nx + checkpoint + frame
    disk = checkpoint * 2 + ((frames + 1) * frame if vtk else 0)  # + a checkpoint's temp file
    return dict(nx=nx, ny=ny, cells=cells, memory_bytes=memory, frame_bytes=frame,
                checkpoint_bytes=checkpoint, frames=frames, disk_bytes=disk)


def gb(n):
    return f"{n / 1e9:.3g} GB"


def size(n):
    if n >= 1 << 20:
        return f"{n / (1 << 20):g} MiB"
    return f"{n / 1024:g} KiB"
