"""The floor of the configs: limits, types, names in messages, resources.

What every config section and every geometry's schema uses: :data:`LIMITS`
(the caps checked before anything is allocated), :func:`check_type` (a
value of a key against its type), :func:`check_all` (a list of checks, one
line naming the first key that fails), :func:`name` and :func:`suggest` (keys
in messages), :func:`available_memory`, :func:`check_memory` (the one memory check
of the configs and the models), :func:`column_sizes` (the bytes of a column
deposit's arrays, frames and checkpoints).  A schema is ``section ->
key -> (type, default, help[, unit kind])``; the optional fourth entry is the
kind of a dimensional key (:mod:`.units`: ``"length"``, ``"time"``...).
"""

import difflib
import math
import os
import re
from pathlib import Path

from ..errors import ConfigError, ParameterError, quote

__all__ = ["LIMITS", "check_type", "check_all", "name", "suggest",
           "available_memory", "check_memory", "column_sizes", "gb", "size"]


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


def check_type(where, value, kind):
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
        return [check_type(f"{where}[{k}]", v, float) for k, v in enumerate(value)]
    if not isinstance(value, str):
        raise ConfigError(f"{where} = {quote(value)}: must be a string")
    return value


def check_all(cfg, checks):
    """``checks``: ``[(key, ok, why)]``; the first that fails is a ConfigError naming the key."""
    for key, ok, why in checks:
        if not ok:
            section, field = key.split(".")
            raise ConfigError(f"{key} = {quote(cfg[section][field])}: {why}")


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


def check_memory(need, key, value, what, lower=False, error=ParameterError):
    """Refuse arrays of ``need`` bytes that do not fit in :func:`available_memory`.

    The one check of a config's resolver (``error=ConfigError``, ``key`` dotted) and of
    a model's constructor (a ParameterError naming its argument): one line naming
    ``key = value``, ``what`` is being allocated ("200 x 400 deposit cells"), the bytes
    needed (``lower``: at least) and those available.  Nothing is refused when the
    available memory cannot be read.
    """
    avail = available_memory()
    if avail is None or need <= avail:
        return
    raise error(f"{key} = {quote(value)}: {what} need {'at least' if lower else 'about'} "
                f"{gb(need)} of memory, this machine has {gb(avail)} available")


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
