"""numba's ``njit``, with a compile cache that cannot go stale.

numba keys a cached function on its own source file only: a compiled loop
that calls a kernel of another module keeps the old kernel after that module
changes (numba issue #1833; "cache invalidation fails to recognize changes in
functions defined in a different file", numba's documentation).  An edited
or upgraded package would then run old code, or crash with
``NRT_adapt_ndarray_to_python: descr is NULL``.

Every kernel of the package is compiled with :func:`njit` from here, which
puts the cache of ``cache=True`` functions in a directory named by a hash of
all the package's sources and numba's version (:func:`cache_dir`): any change
to any module starts a new, empty cache.  ``NUMBA_CACHE_DIR``, if set, is
respected as the parent directory.  numba's global setting is restored after
each decoration, so the user's own numba functions are not affected.
"""

import hashlib
import os
from pathlib import Path

import numba
from numba.core import config

__all__ = ["njit", "cache_dir", "source_hash"]

_PACKAGE = Path(__file__).resolve().parent


def source_hash(package=_PACKAGE):
    """SHA-256 (first 16 hex digits) of the package's ``*.py`` files and numba's version."""
    h = hashlib.sha256(numba.__version__.encode())
    for p in sorted(Path(package).rglob("*.py")):
        h.update(b"\0" + p.relative_to(package).as_posix().encode() + b"\0")
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


_HASH = source_hash()


def cache_dir():
    """Where the package's compiled kernels are cached (created by numba on first use)."""
    base = os.environ.get("NUMBA_CACHE_DIR")
    if base:
        return os.path.join(base, f"fipy_granular-{_HASH}")
    if os.access(_PACKAGE, os.W_OK):
        return str(_PACKAGE / "__pycache__" / f"numba-{_HASH}")
    user = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(user, "fipy_granular", f"numba-{_HASH}")


def njit(*args, **kwargs):
    """``numba.njit``; with ``cache=True`` the cache lives in :func:`cache_dir`.

    The directory is ``NUMBA_CACHE_DIR/fipy_granular-<hash>`` if that
    variable is set, else the package's ``__pycache__/numba-<hash>``, else
    (a read-only install) ``~/.cache/fipy_granular/numba-<hash>``; if none
    can be written, numba falls back to its own places, keyed by file.
    """
    def decorate(func):
        if not kwargs.get("cache"):
            return numba.njit(**kwargs)(func)
        saved = config.CACHE_DIR
        config.CACHE_DIR = cache_dir()
        try:
            return numba.njit(**kwargs)(func)
        finally:
            config.CACHE_DIR = saved
    if len(args) == 1 and callable(args[0]) and not kwargs:
        return decorate(args[0])
    if args:
        raise TypeError("njit: give options as keywords")
    return decorate
