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
           "SimulationError", "quote", "QUOTE_LIMIT"]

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
