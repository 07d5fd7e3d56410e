"""The finished fill a discharge empties: its output directory, read and checked (untrusted).

A fill's directory holds ``config.toml`` and ``checkpoint.npz``; the
package's own reader (:func:`fipy_granular.run.resume.resume_state`) checks
them against each other before anything is used, and the checkpoint's meta
must be marked complete (a run that has written its results).  The fill is
rebuilt through the registry (its geometry's ``build`` and the model's
``restore``, which checks the deposit's books), so a discharge never
imports another geometry.  Nothing is written into the fill's directory.

The deposit's volumes are its cells' with the surface layer laid on top
(:meth:`~fipy_granular.numerics.deposit.Deposit.fields`); the grains still
rolling when the fill ended come to rest on their own column (laid on its
top), so that what the discharge starts from is all that was poured.
"""

import math
import os
from pathlib import Path

import numpy as np

from ...errors import CheckpointError, ConfigError, quote

__all__ = ["Fill", "read_fill", "fill_path", "fill_of_model", "fill_of_cylinder", "FILL_KEY",
           "FILL_KINDS", "SNAPSHOT", "save_snapshot", "read_snapshot"]

#: the file in a discharge's output directory that holds what it needs of its fill (the
#: directory stands alone: info, redraw and resume work once the fill is moved or deleted)
SNAPSHOT = "fill.npz"
#: a snapshot's arrays and numbers: the :class:`Fill`'s attributes (its mixture is rebuilt
#: from its config's [mixture], as the fill's geometry builds it)
_ARRAYS = {"volume1": "f", "volume2": "f", "floor_rows": "i", "floor": "f"}
_NUMBERS = {"dx": float, "dy": float, "length": float, "height": float, "grain_size": float,
            "v": float, "gamma": float, "gravity": float, "total_volume": float,
            "repose_angle": float, "surface_layer": float, "spout_radius": float,
            "nx": int, "ny": int, "small_angle": bool, "flat": bool, "axisymmetric": bool}
_snapshots = {}

#: the geometries whose finished fill a discharge empties (asked of the registry by name)
FILL_KINDS = ("silo", "cylinder")

#: the config key that names the fill
FILL_KEY = "discharge.fill"
_cache = {}


class Fill:
    """What a discharge needs of a finished 2-D fill (model units, as its build gives them).

    Attributes
    ----------
    path : Path
    cfg : dict
        The fill's resolved config.
    volume1, volume2 : ndarray, shape (ny, nx)
        Each species' volume per cell, the surface layer and the settled
        rolling grains included.
    dx, dy, length, height : float
    nx, ny : int
    grain_size, v, gamma : float
        The fill's mixture's d, v and gamma.
    gravity : float
        g in grain units (``d gamma^2``): 1 with the package's default
        rolling speed ``v = sqrt(g d)``; ``g / (gamma^2 d)`` when the fill's
        ``[units]`` give the rolling speed or the collision rate.
    poured : (float, float)
        What the fill poured of each species (its mass balance; a finished fill's).
    total_volume : float
        What the silo holds at the discharge's start (both species).
    repose_angle : float
        Degrees: the mean of the two pure repose angles.
    mixture : Mixture
        The fill's mixture (its surface flow runs on the discharge's free surface).
    surface_layer : float
        The fill's static surface layer (model length).
    small_angle : bool
        The fill's angle option.
    flat : bool
        Whether the floor is flat.
    floor_rows : ndarray of int
        Each column's first open row (the floor as a staircase of rows; 0 when flat).
    floor : ndarray
        The fill's floor height at each column (model length).
    """


def fill_path(value, base_dir=None):
    """The absolute path of the fill's directory a config names (relative to ``base_dir``)."""
    if not isinstance(value, str) or not value or "\x00" in value:
        raise ConfigError(f"{FILL_KEY} = {quote(value)}: must be the path of a finished "
                          "fill's output directory")
    path = Path(value)
    if not path.is_absolute():
        path = Path(os.getcwd() if base_dir is None else base_dir) / path
    return Path(os.path.normpath(os.path.abspath(path)))


def _file_stamp(path):
    try:
        st = os.stat(path)
        return (str(path), st.st_size, st.st_mtime_ns, st.st_ino)
    except OSError:
        return None


def _stamp(path):
    out = []
    for name in ("config.toml", "checkpoint.npz"):
        try:
            st = os.stat(path / name)
            out.append((st.st_size, st.st_mtime_ns, st.st_ino))
        except OSError:
            out.append(None)
    return tuple(out)


def read_fill(value, base_dir=None, state=None):
    """The :class:`Fill` in the directory ``value`` names; ConfigError naming ``discharge.fill``.

    With ``state`` (the fingerprint ``discharge.fill_state`` recorded when the
    discharge was configured), the discharge's own copy of its fill is taken
    instead when there is one (:data:`SNAPSHOT` in ``base_dir``, the
    discharge's output directory, :func:`read_snapshot`): the fill's
    directory is then not looked at.  Refused (one line): not a directory,
    not a run's directory of this package (or an unreadable one), a run that
    has not finished, a geometry other than the 2-D silo, a floor that is not
    flat.
    """
    path = fill_path(value, base_dir)
    where = f"{FILL_KEY} = {quote(str(value))}"
    if state is not None:  # the discharge's own copy (read again when its file changed)
        key = (str(path), state)
        hit = _snapshots.get(key)
        snap = None if hit is None else hit[1]
        if base_dir is not None:
            stamp = _file_stamp(Path(base_dir) / SNAPSHOT)
            if hit is None or hit[0] != stamp:
                snap = read_snapshot(Path(base_dir) / SNAPSHOT, state, where)
                _snapshots.clear()
                if snap is not None:
                    _snapshots[key] = (stamp, snap)
        if snap is not None:
            return snap
    if not path.is_dir():
        raise ConfigError(f"{where}: no such directory (give the output directory of a "
                          "finished fill)")
    key = str(path)
    stamp = _stamp(path)
    hit = _cache.get(key)
    if hit is not None and hit[0] == stamp:
        return hit[1]
    from ...config.files import read_toml
    from ...run.resume import resume_state
    from .. import geometry_of
    try:  # a discharge's own directory is no fill (and one that names itself would recurse)
        raw = read_toml(path / "config.toml")
    except ConfigError:
        raw = {}
    if isinstance(raw, dict) and "discharge" in raw:
        raise ConfigError(f"{where}: the output directory of a discharge, not of a fill")
    try:
        cfg, state, meta = resume_state(None, path)
    except (ConfigError, CheckpointError) as exc:
        text = " ".join(str(exc).split())
        why = text.split(": ", 1)[1] if text.startswith("resume = ") and ": " in text else text
        why = why.replace("; nothing to resume", "")
        raise ConfigError(f"{where}: not the output directory of a finished fill ({why})") \
            from None
    if meta.get("complete") is not True:
        raise ConfigError(f"{where}: that fill has not finished (its checkpoint is not marked "
                          f"complete); finish it first with `fipy-granular run --resume {path}`")
    geo = geometry_of(cfg)
    if geo.name not in FILL_KINDS:
        raise ConfigError(f"{where}: a {geo.name} run; a discharge empties the fill of a 2-D "
                          "silo or of a cylinder")
    model, _ = geo.build(cfg)
    model.restore(state)
    fill = (fill_of_cylinder(model, cfg, where) if geo.name == "cylinder" else
            fill_of_model(model, cfg, where))
    fill.path = path
    # what the discharge was configured from: the fill's config and final state
    fill.fingerprint = f"{meta.get('config_hash')}:{state['steps']}:{float(state['t'])!r}"
    _cache.clear()  # one fill at a time is enough
    _cache[key] = (stamp, fill)
    return fill


def save_snapshot(fill, path):
    """Write what a discharge needs of its ``fill`` (:class:`Fill`) to ``path`` (atomically;
    :func:`read_snapshot` reads it back, bit for bit)."""
    from ...io.checkpoint import save_checkpoint
    state = {k: np.asarray(getattr(fill, k), dtype=np.int64 if kind == "i" else float)
             for k, kind in _ARRAYS.items()}
    t, steps = fill.fingerprint.split(":")[-2:][::-1]  # the fill's end (a checkpoint has them)
    state.update(t=float(t), steps=int(steps))
    meta = {k: kind(getattr(fill, k)) for k, kind in _NUMBERS.items() if hasattr(fill, k)}
    meta.update(kind="fill snapshot", path=str(fill.path), fingerprint=fill.fingerprint,
                poured=[float(p) for p in fill.poured], cfg=fill.cfg)
    save_checkpoint(path, state, meta)


def read_snapshot(path, state, where):
    """The :class:`Fill` a discharge's :data:`SNAPSHOT` holds, or None when there is none or
    it is another fill's (its fingerprint is not ``state``); ConfigError (one line naming
    ``where``) when it is unusable.  The file is untrusted: its arrays' headers, shapes and
    values are checked, its numbers' types."""
    from ...config.mixture import mixture_from_config
    from ...errors import check_state
    from ...io.checkpoint import load_checkpoint
    path = Path(path)
    if not path.is_file():
        return None
    try:
        arrays, meta = load_checkpoint(path)  # its shapes are in its meta: checked below
        if meta.get("kind") != "fill snapshot" or meta.get("fingerprint") != state:
            return None
        fill = Fill()
        for k, kind in _NUMBERS.items():
            if k in meta:
                v = meta[k]
                if isinstance(v, bool) != (kind is bool) or not isinstance(v, (int, float)) \
                        or (kind is int and not isinstance(v, int)) or not math.isfinite(v):
                    raise CheckpointError(f"{k} = {quote(v)}: not a {kind.__name__}")
                setattr(fill, k, kind(v))
        missing = [k for k in _NUMBERS if k != "spout_radius" and not hasattr(fill, k)]
        if missing:
            raise CheckpointError(f"{missing[0]} is missing")
        ny, nx = fill.ny, fill.nx
        extra = sorted(set(arrays) - set(_ARRAYS) - {"t", "steps"})
        if extra:
            raise CheckpointError(f"unexpected array {quote(extra[0])}")
        check_state(arrays, {"volume1": ((ny, nx), "f", 0.0, None),
                             "volume2": ((ny, nx), "f", 0.0, None),
                             "floor_rows": ((nx,), "i", 0, ny - 1),
                             "floor": ((nx,), "f", None, None)}, where=path.name)
        cfg, poured = meta.get("cfg"), meta.get("poured")
        if not isinstance(cfg, dict) or not isinstance(cfg.get("mixture"), dict) or \
                not isinstance(poured, list) or len(poured) != 2:
            raise CheckpointError("its config or its poured volumes are missing")
        fill.volume1, fill.volume2 = arrays["volume1"], arrays["volume2"]
        fill.floor_rows, fill.floor = arrays["floor_rows"], arrays["floor"]
        fill.poured = (float(poured[0]), float(poured[1]))
        fill.cfg, fill.fingerprint = cfg, state
        fill.path = Path(str(meta.get("path")))
        fill.mixture = mixture_from_config(cfg["mixture"])
    except (CheckpointError, ConfigError, KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: the discharge's copy of its fill, {path}, is unusable "
                          f"({' '.join(str(exc).split())[:160]})") from None
    return fill


def fill_of_model(model, cfg, where, planned=False):
    """The :class:`Fill` of a 2-D silo's model (finished, or ``planned``: its grid, mixture and
    the volume it will hold, no volumes per cell) and its resolved config.

    ``where`` names the key a refusal names (a floor that is not flat).
    """
    dep = model.deposit
    fill = Fill()
    fill.path, fill.cfg, fill.fingerprint = None, cfg, None
    fill.flat = bool(np.all(dep.floor == 0.0))
    # the floor as a staircase of rows: each column opens at its first cell with room (a
    # cell the floor cuts is taken whole: its grains fit, the rest of it is room)
    fill.floor_rows = np.argmax(dep.cap > 0, axis=0).astype(np.int64)
    fill.floor = dep.floor.copy()
    if planned:
        fill.volume1 = fill.volume2 = None
        start = dep.totals()
        poured = model.schedule.total(0.0, model_until(cfg))
        fill.total_volume = float(sum(start) + sum(poured))
    else:
        f = dep.fields()
        v1, v2 = f["volume1"].copy(), f["volume2"].copy()
        cap = dep.cap
        for i in range(dep.nx):  # the rolling grains come to rest on their column
            _lay(v1, v2, cap, i, float(model.R1[i]) * dep.dx, float(model.R2[i]) * dep.dx,
                 where)
        fill.volume1, fill.volume2 = v1, v2
        fill.total_volume = float(v1.sum() + v2.sum())
        fill.poured = tuple(sp["poured"] for sp in model.mass_balance().values())
    fill.dx, fill.dy = dep.dx, dep.dy
    fill.nx, fill.ny = dep.nx, dep.ny
    fill.length, fill.height = dep.length, dep.height
    mix = model.mixture
    fill.grain_size, fill.v, fill.gamma = mix.grain_size, mix.v, mix.gamma
    t11, t22, _, _ = mix.angles
    fill.repose_angle = math.degrees(0.5 * (t11 + t22))
    fill.mixture = mix
    fill.surface_layer = float(model.surface_layer)
    fill.small_angle = bool(model.small_angle)
    fill.gravity = _gravity(cfg)
    fill.axisymmetric = False
    return fill


def fill_of_cylinder(model, cfg, where):
    """The :class:`Fill` of a finished cylinder (its rings ``[r_s, r_w]``), on rings from the
    axis.

    The discharge's grid is ``n = round(r_w / dr)`` rings of ``[0, r_w]`` (the fill's dr,
    adjusted to end at the wall); each row's volumes (the cells' true volumes, the surface
    layer and the settled rolling grains included) are remapped by the overlap of the old
    and new rings' areas, the volume per unit area uniform within a ring: conservative to
    round-off, a layer's rows kept, the composition mixed over at most two rings.  Nothing
    lay within the spout's radius ``r_s``: the discharge starts with that hole (its slides
    fill it at once).
    """
    from .axisymmetric import ring_areas
    dep = model.deposit
    if not np.all(dep.floor == 0.0):
        raise ConfigError(f"{where}: its floor is not flat; a cylinder's discharge empties a "
                          "flat floor only (the 2-D silo's may be any)")
    f = dep.fields()
    v1, v2 = f["volume1"].copy(), f["volume2"].copy()
    cap = dep.cap * dep.area[None, :]
    for i in range(dep.nx):  # the rolling grains come to rest on their ring
        _lay(v1, v2, cap, i, float(model.R1[i]) * dep.area[i], float(model.R2[i]) *
             dep.area[i], where)
    rw, rs = dep.radius, dep.spout_radius
    n = max(int(round(rw / dep.dr)), 3)
    dr = rw / n
    old = dep.faces
    new = np.arange(n + 1) * dr
    new[-1] = rw
    lo = np.maximum(new[:-1, None], old[None, :-1])
    hi = np.minimum(new[1:, None], old[None, 1:])
    overlap = np.pi * np.clip(hi ** 2 - lo ** 2, 0.0, None)  # (n, nr)
    share = overlap / dep.area[None, :]  # of each old ring's area in each new ring
    share /= share.sum(axis=0, keepdims=True)  # exactly 1 for each old ring
    fill = Fill()
    fill.path, fill.cfg, fill.fingerprint = None, cfg, None
    fill.flat = True
    fill.floor_rows = np.zeros(n, dtype=np.int64)
    fill.floor = np.zeros(n)
    fill.volume1, fill.volume2 = v1 @ share.T, v2 @ share.T
    fill.total_volume = float(v1.sum() + v2.sum())
    fill.poured = tuple(sp["poured"] for sp in model.mass_balance().values())
    fill.dx, fill.dy = dr, dep.dy
    fill.nx, fill.ny = n, dep.ny
    fill.length, fill.height = rw, dep.height
    fill.spout_radius = rs
    room = ring_areas(n, dr)[None, :] * dep.dy * (1 + 1e-9)
    if np.any(fill.volume1 + fill.volume2 > room):
        raise ConfigError(f"{where}: its deposit does not fit the discharge's rings")
    mix = model.mixture
    fill.grain_size, fill.v, fill.gamma = mix.grain_size, mix.v, mix.gamma
    t11, t22, _, _ = mix.angles
    fill.repose_angle = math.degrees(0.5 * (t11 + t22))
    fill.mixture = mix
    fill.surface_layer = float(model.surface_layer)
    fill.small_angle = bool(model.small_angle)
    fill.gravity = _gravity(cfg)
    fill.axisymmetric = True
    return fill


def model_until(cfg):
    """The end time (model units) of the fill a resolved config describes (its geometry's)."""
    from .. import geometry_of
    return geometry_of(cfg).until(cfg)


def _gravity(cfg):
    """g in grain units (d gamma^2) of the fill's config: 1 with the default ``v = sqrt(g d)``."""
    if not cfg.get("units"):
        return 1.0
    from ...config.units import has_units, record_of
    record = record_of(cfg)
    if not has_units(record) or record.get("speed_from") == "gravity":
        return 1.0
    g = record.get("gravity") or 9.81
    return g / (record["collision_rate"] ** 2 * record["grain_size"])


def _lay(v1, v2, cap, i, a1, a2, where):
    """Lay ``(a1, a2)`` on column i above its top occupied cell (the cells' room first)."""
    total = a1 + a2
    if total <= 0.0:
        return
    ny = v1.shape[0]
    occupied = np.nonzero(v1[:, i] + v2[:, i] > 0)[0]
    j = int(occupied[-1]) if occupied.size else 0
    while total > 1e-300 and j < ny:
        room = cap[j, i] - v1[j, i] - v2[j, i]
        if room > 0:
            take = min(room, total)
            p1 = a1 * take / total
            p2 = take - p1
            v1[j, i] += p1
            v2[j, i] += p2
            a1, a2 = max(a1 - p1, 0.0), max(a2 - p2, 0.0)
            total = a1 + a2
        j += 1
    if total > 0.0 and total > 1e-9 * cap.max():  # (the max only when something is left)
        raise ConfigError(f"{where}: its deposit fills the silo to the top; nothing to lay the "
                          "rolling grains on")
