"""The errors every room of the package raises, and how a value is quoted in them.

The lowest floor: imports nothing of the package, so any module may use it.
The command line maps each error to an exit status:

==================  ======  ==================================================
error               status  meaning
==================  ======  ==================================================
ParameterError      2       a model or geometry parameter out of its range
ConfigError         2       a config or sweep file that cannot be used
CheckpointError     2       a checkpoint (or series file) that cannot be used
OutputError         2       an output directory the package may not write to
                            (not its own, in use by another run, a file)
WriteError          1       a write that failed (disk full, read-only,
                            permission); the last good files are kept
SimulationError     1       the state turned non-finite, or the silo overflowed
==================  ======  ==================================================

Every message is one line that names the offending key and its value,
quoted by :func:`quote` (at most about 80 characters of it).
"""

__all__ = ["ParameterError", "ConfigError", "CheckpointError", "OutputError", "WriteError",
           "SimulationError", "quote", "QUOTE_LIMIT", "check_finite", "check_positive",
           "check_nonnegative", "check_fraction", "check_count", "check_state"]

import math

#: characters of a value quoted in an error message
QUOTE_LIMIT = 80


class ParameterError(ValueError):
    """A parameter out of its range; the message names it and its value."""


class ConfigError(ValueError):
    """An invalid config: the message names the key and its value, on one line."""


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be used for this run; the message says why."""


class OutputError(ValueError):
    """An output directory that may not be written: not the package's, in use, or a file."""


class WriteError(RuntimeError):
    """A write that did not succeed (ENOSPC, EROFS, EACCES...); earlier files are intact."""


class SimulationError(RuntimeError):
    """The state turned non-finite or negative, or the silo overflowed."""


def quote(value, limit=QUOTE_LIMIT):
    """``repr(value)`` cut to about ``limit`` characters, on one line.

    Long or multi-line values (a 50 MB string, a binary blob) are shown by
    their head and their length only, so an error line stays one line.
    """
    try:
        text = repr(value)
    except Exception:  # a hostile __repr__
        text = f"<{type(value).__name__}>"
    text = text.replace("\n", "\\n").replace("\r", "\\r")
    if len(text) <= limit:
        return text
    return f"{text[:limit - 20]}... ({len(text)} characters)"


# ------------------------------------------------------------------ value checks
# The checks every room uses on the numbers it is given (the Python API checks what
# the configs check): each returns the value as a Python number or raises a one-line
# ParameterError naming the parameter.

def _is_bool(value):
    """A bool, Python's or numpy's (``numpy.bool_`` is no ``bool`` subclass, and
    ``float(numpy.True_)`` is 1.0), by its type's name: this floor imports no numpy."""
    return isinstance(value, bool) or (type(value).__name__ in ("bool_", "bool") and
                                       type(value).__module__ == "numpy")


def check_flag(name, value):
    """``value`` as a bool if it is one (Python's or numpy's), else :class:`ParameterError`:
    a config's ``true``/``false`` and nothing else (``"no"`` is a true string)."""
    if not _is_bool(value):
        raise ParameterError(f"{name} = {quote(value)}: must be True or False")
    return bool(value)


def check_finite(name, value):
    """``value`` as a finite float (not a bool, not a string: a config refuses ``"100"``
    too), else :class:`ParameterError`."""
    if _is_bool(value) or isinstance(value, (str, bytes)):
        raise ParameterError(f"{name} = {quote(value)}: must be a number")
    try:
        value = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} = {quote(value)}: must be a number") from None
    if not math.isfinite(value):
        raise ParameterError(f"{name} = {quote(value)}: must be finite")
    return value


def check_positive(name, value):
    """``value`` as a finite float > 0, else :class:`ParameterError`."""
    value = check_finite(name, value)
    if value <= 0.0:
        raise ParameterError(f"{name} = {quote(value)}: must be > 0")
    return value


def check_nonnegative(name, value):
    """``value`` as a finite float >= 0, else :class:`ParameterError`."""
    value = check_finite(name, value)
    if value < 0.0:
        raise ParameterError(f"{name} = {quote(value)}: must be >= 0")
    return value


def check_fraction(name, value):
    """``value`` as a float in [0, 1], else :class:`ParameterError`."""
    value = check_finite(name, value)
    if not 0.0 <= value <= 1.0:
        raise ParameterError(f"{name} = {quote(value)}: must lie in [0, 1]")
    return value


def check_count(name, value, minimum):
    """``value`` as an int >= ``minimum`` (not a bool, no fraction), else :class:`ParameterError`."""
    try:
        ivalue = int(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} = {quote(value)}: must be an integer") from None
    if _is_bool(value) or ivalue != value or ivalue < minimum:
        raise ParameterError(f"{name} = {quote(value)}: must be an integer >= {minimum}")
    return ivalue


def check_state(state, spec, where="checkpoint"):
    """A state dict (a checkpoint's arrays) against a spec; :class:`CheckpointError` naming it.

    ``spec`` is ``{name: (shape, kind, lo, hi)}`` (``kind`` ``"f"`` float64 or
    ``"i"`` int64; ``lo``, ``hi`` inclusive bounds or None): every name must
    be there with that shape and kind, floats finite, values within the
    bounds.  The one check of a state, run by the checkpoint reader
    (:func:`fipy_granular.io.checkpoint.load_checkpoint`) and by every model's
    ``restore`` (a state from the Python API), before compiled code sees it.
    """
    import numpy as np
    missing = [k for k in spec if k not in state]
    if missing:
        raise CheckpointError(f"{where}: array {missing[0]!r} is missing")
    for name, (shape, kind, lo, hi) in spec.items():
        arr = np.asarray(state[name])
        if arr.shape != tuple(shape):
            raise CheckpointError(f"{where}: array {name!r} has shape {arr.shape}, expected "
                                  f"{tuple(shape)}")
        if arr.dtype.kind not in (("f",) if kind == "f" else ("i", "u")):
            raise CheckpointError(f"{where}: array {name!r} has dtype {arr.dtype}, expected "
                                  f"{'float64' if kind == 'f' else 'int64'}")
        if kind == "f" and not np.all(np.isfinite(arr)):
            bad = arr[~np.isfinite(arr)].flat[0].item()
            raise CheckpointError(f"{where}: array {name!r} holds a non-finite value ({bad!r})")
        if lo is not None and arr.size and arr.min() < lo:
            raise CheckpointError(f"{where}: array {name!r} holds {arr.min().item()!r}, below "
                                  f"its lower bound {lo!r}")
        if hi is not None and arr.size and arr.max() > hi:
            raise CheckpointError(f"{where}: array {name!r} holds {arr.max().item()!r}, above "
                                  f"its upper bound {hi!r}")
