"""The process's signals around a command (:mod:`fipy_granular.cli`): ignored while finished
work is reported, and the exit at once of an interrupted command."""

import os
import sys

__all__ = ["signals_ignored", "exit_interrupted"]


def signals_ignored(sigs=("SIGINT", "SIGTERM")):
    """A context in which SIGINT and SIGTERM are ignored (the work is done and being
    reported); the handlers are put back after it (an ignored SIGINT would be inherited by
    every process started later).  Not the main thread: nothing is changed."""
    import contextlib
    import signal
    stack = contextlib.ExitStack()
    for name in sigs:
        try:
            stack.callback(signal.signal, getattr(signal, name),
                           signal.signal(getattr(signal, name), signal.SIG_IGN) or
                           signal.SIG_DFL)
        except ValueError:  # not the main thread: signals are not this thread's to change
            break
    return stack


def exit_interrupted(status):
    """Exit an interrupted command now: its checkpoint is written and synced, its one line
    printed; what is left is the interpreter's teardown (numba's and llvmlite's, about 0.3 s,
    a second on a loaded machine), which a stop asked to end within a second does not wait
    for.  The output streams are flushed first.  Not where Dask is loaded (a sweep: its
    clusters close at exit), and only for the command itself
    (:func:`fipy_granular.cli.shell_main`), never for a caller of
    :func:`fipy_granular.cli.main` (tests, scripts)."""
    if "distributed" in sys.modules or "dask" in sys.modules:
        return
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(status)
