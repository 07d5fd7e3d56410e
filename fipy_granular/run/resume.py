"""A run's checkpoint meta and how a resume reads an output directory back (untrusted).

The meta (:func:`checkpoint_meta`) records the package's version and format,
the hash of the config, the frame times written and the values recorded at
them; :func:`resume_state` reads ``config.toml`` and ``checkpoint.npz`` of an
output directory and checks them against each other and against the run's
frame times before a model is touched.
"""

import math
import os

import numpy as np

from .. import __version__
from ..config.api import config_hash, load
from ..errors import CheckpointError, ConfigError
from ..geometries import geometry_of
from ..io.checkpoint import META_MAX_CHARS, load_checkpoint

__all__ = ["CHECKPOINT_FORMAT", "checkpoint_meta", "checkpoint_bytes", "check_meta",
           "resume_state"]

#: version of the checkpoint layout (2: frames and frame_means owned by the controller; the meta
#: keeps that name for the values recorded at the frames, whatever the geometry records)
CHECKPOINT_FORMAT = 2


def checkpoint_meta(cfg, model, complete, frames, frame_values, elapsed, h_start):
    """The meta of a run's checkpoint: the versions, the config's hash, the frames written."""
    return dict(version=__version__, format=CHECKPOINT_FORMAT, config_hash=config_hash(cfg),
                t=model.t, steps=model.steps, complete=complete, frames=list(frames),
                frame_means=[list(m) for m in frame_values], wall_time=model.wall_time,
                elapsed=elapsed, h_start=h_start)


def checkpoint_bytes(spec):
    """The largest checkpoint this run can write: its arrays, the meta (UTF-32) and zip overhead."""
    data = sum(8 * max(int(np.prod(shape)), 1) for shape, *_ in spec.values())
    return int(1.1 * data) + 4 * META_MAX_CHARS + 2**16


def check_meta(meta, times, where):
    """The untrusted meta of a checkpoint: types, frames on this run's frame times."""
    def bad(what):
        return CheckpointError(f"resume = {where!r}: checkpoint {what}")
    if not isinstance(meta, dict):
        raise bad("meta is not a table")
    if meta.get("format") != CHECKPOINT_FORMAT or not isinstance(meta.get("version"), str) \
            or meta["version"].split(".")[:2] != __version__.split(".")[:2]:
        raise CheckpointError(f"resume = {where!r}: checkpoint written by fipy_granular "
                              f"{str(meta.get('version'))[:20]} (format "
                              f"{str(meta.get('format'))[:20]}), this is {__version__} (format "
                              f"{CHECKPOINT_FORMAT}): not compatible")
    frames = meta.get("frames", [])
    if not isinstance(frames, list) or len(frames) > len(times):
        raise bad("frames: not a list of this run's frame times")
    for t, want in zip(frames, times):
        if isinstance(t, bool) or not isinstance(t, (int, float)) or \
                not math.isclose(t, want, rel_tol=1e-12, abs_tol=1e-300):
            raise bad("frames: not this run's frame times")
    means = meta.get("frame_means", [])
    if not isinstance(means, list) or len(means) > len(frames) or not all(
            isinstance(m, list) and len(m) == 2 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in m) for m in means):
        raise bad("frame_means: not pairs of finite numbers, one per frame")
    h = meta.get("h_start", 0.0)
    if isinstance(h, bool) or not isinstance(h, (int, float)) or not math.isfinite(h):
        raise bad("h_start: not a finite height")
    for key in ("wall_time", "elapsed"):
        v = meta.get(key, 0.0)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v < 1e12:
            raise bad(f"{key}: not a number of seconds")
    if not isinstance(meta.get("complete", False), bool):
        raise bad("complete: not true or false")


def _differences(there, here, prefix=""):
    """The keys (dotted, in sorted order) where two resolved configs differ, with both
    values: ``["silo.length = 20.0 in the run, 22.0 given", ...]``.  A key left out and
    one set to None are the same; a section only one side has is named as such."""
    from ..config.base import name, shown
    out = []
    for key in sorted(set(there) | set(here), key=str):
        a, b = there.get(key), here.get(key)
        if a == b and type(a) is type(b):
            continue
        dotted = f"{prefix}{name(key)}"
        if isinstance(a, dict) and isinstance(b, dict):
            out += _differences(a, b, dotted + ".")
        elif isinstance(a, dict) or isinstance(b, dict):
            out.append(f"[{dotted}] {'only in the run' if isinstance(a, dict) else 'only given'}")
        else:
            out.append(f"{dotted} = {shown(a) if a is not None else 'unset'} in the run, "
                       f"{shown(b) if b is not None else 'unset'} given")
    return out


def _kind(cfg):
    """The geometry a resolved config runs, by its section ("silo" by default)."""
    from ..geometries import GEOMETRIES, geometry
    return next(k for k in GEOMETRIES if geometry(k) is geometry_of(cfg))


def _difference_text(there, here, most=3):
    """The first ``most`` differences of :func:`_differences`, and how many more; or, for
    another kind of run, just that."""
    if _kind(there) != _kind(here):
        return f"that directory holds a {_kind(there)} run, the config given is a {_kind(here)}"
    found = _differences(there, here)
    more = f"; {len(found) - most} more" if len(found) > most else ""
    return "; ".join(found[:most]) + more if found else "compare with its config.toml"


def resume_state(cfg, out):
    """The config, checkpoint state and meta of an existing run directory, all checked.

    A run stopped before its first checkpoint (its ``config.toml`` written, no
    ``checkpoint.npz``) gives ``(config, None, {})``: it starts again from that config."""
    cfg_path, ckpt = out / "config.toml", out / "checkpoint.npz"
    if not cfg_path.is_file():
        raise ConfigError(f"resume = {str(out)!r}: config.toml is missing there (or not a "
                          "regular file); nothing to resume")
    early = not os.path.lexists(ckpt)  # stopped before its first checkpoint was written
    if not early and not ckpt.is_file():
        raise ConfigError(f"resume = {str(out)!r}: checkpoint.npz is not a regular file; "
                          "nothing to resume")
    stored = load(cfg_path)
    if cfg is not None and config_hash(cfg) != config_hash(stored):
        raise CheckpointError(f"resume = {str(out)!r}: the checkpoint was made by a different "
                              f"config ({_difference_text(stored, cfg)}); run without "
                              "--resume or with that config")
    if early:  # nothing computed yet: the run starts from its own config.toml, at t = 0
        return stored, None, {}
    geo = geometry_of(stored)
    spec = geo.state_spec(stored)
    state, meta = load_checkpoint(ckpt, spec=spec, max_bytes=checkpoint_bytes(spec))
    times = geo.frame_times(stored, geo.until(stored))
    check_meta(meta, times, str(out))
    if meta.get("config_hash") != config_hash(stored):
        raise CheckpointError(f"resume = {str(out)!r}: checkpoint and config.toml do not belong "
                              "together")
    if not 0 <= state["t"] <= times[-1]:
        raise CheckpointError(f"resume = {str(out)!r}: checkpoint time {state['t']!r} outside "
                              f"the run [0, {times[-1]:g}]")
    # the frames written are those due by its time: all before t, and the one at t or not yet
    written = len(meta.get("frames", []))
    due = (sum(1 for x in times if x < state["t"]), sum(1 for x in times if x <= state["t"]))
    if written not in due:
        raise CheckpointError(f"resume = {str(out)!r}: checkpoint lists {written} frames "
                              f"written by t = {state['t']!r}, where the run writes "
                              f"{due[0]}{'' if due[0] == due[1] else f' or {due[1]}'}")
    return stored, state, meta
