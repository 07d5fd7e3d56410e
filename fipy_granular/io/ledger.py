"""The ledger of an output directory: which of its files the package wrote.

A directory the package owns carries its marker (:data:`MARKER`) and a
ledger, :data:`LEDGER` (``.fipy-granular.files``): one file name per line,
every file the package has put there.  :func:`claim` is called before a
file is put in place (by :func:`~fipy_granular.io.atomic.atomic_write_bytes`
and the picture writer):

- in a directory without the marker it does nothing (the caller's rules
  apply: the package writes only into directories it owns or was given);
- a name already in the ledger may be replaced;
- a new name is appended to the ledger first, so that a kill between the two
  leaves a listed name without its file, never the reverse;
- a file that exists but is not in the ledger was not written by the
  package: it is refused with :class:`~fipy_granular.errors.OutputError`
  and left untouched.

An overwrite removes only files that are in the ledger *and* are named like
an output of the package (:func:`removable`); the ledger itself is read as
untrusted input (:func:`listed`).  A directory without a ledger (removed,
or from a version before the ledger) lists nothing: no file is adopted by
its name alone.
"""

import fnmatch
import os
import re
import stat
from pathlib import Path

from ..errors import OutputError, WriteError, quote
from .names import LEDGER, LOCK_NAME, MARKER, describe_oserror

__all__ = ["RUN_PATTERNS", "SWEEP_PATTERNS", "claim", "listed", "removable", "unlisted",
           "temporaries", "forget"]

#: names of the files a run writes (``fnmatch`` patterns, top level only)
RUN_PATTERNS = ("config.toml", "checkpoint.npz", "fill.npz", "metrics.json", "error.txt",
                "*.png", "*.gif",
                "deposit*.vti", "deposit*.vtp", "deposit*.vtu", "deposit*.vts", "deposit*.pvd",
                "surface*.vtp", "surface*.pvd", "deposit*.h5", "deposit*.xdmf",
                "bed*.vts", "bed*.pvd", "silo3d.vtu")
#: names of the files a sweep writes in its own directory (its cases are run directories)
SWEEP_PATTERNS = ("summary.csv", "summary.nc", "sweep.json", "*.png", "*.gif")

_OWN = (MARKER, LOCK_NAME, LEDGER)
_LEDGER_MAX = 16 * 2**20  # bytes; 10,000 frames of three files take about 1 MB
_cache = {}  # directory -> ((size, mtime_ns, ino), set of names)


#: the package's temporary files: ``mkstemp`` names, ``.<output>.<8 characters>.tmp``, and
#: for pictures ``.<output>.<8 characters>.tmp.<suffix>``
_TEMPORARY = re.compile(r"\.(?P<name>.+)\.[a-z0-9_]{8}\.tmp(?:\.[A-Za-z0-9]{1,8})?")


def _is_temporary(name, patterns):
    """Whether ``name`` is a temporary file of the package for an output named by ``patterns``.

    Only the exact form ``mkstemp`` gives (:data:`_TEMPORARY`): a user's
    ``.deposit.png.backup.tmp`` is not one.
    """
    match = _TEMPORARY.fullmatch(name)
    return match is not None and _named_like_output(match.group("name"), patterns)


def _named_like_output(name, patterns):
    return any(fnmatch.fnmatchcase(name, p) for p in patterns)


def _stamp(path):
    st = os.lstat(path)
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(f"{quote(str(path))}: is not a regular file; this output directory "
                          "was tampered with, choose another --output")
    return st.st_size, st.st_mtime_ns, st.st_ino


def listed(directory):
    """The names in the ledger of ``directory`` (a set), or ``None`` if it has no ledger.

    Raises :class:`OutputError` (one line) for a ledger that is not a regular
    file, is over 16 MB, is not UTF-8, or lists anything but plain file names.
    """
    directory = Path(directory)
    path = directory / LEDGER
    try:
        stamp = _stamp(path)
    except FileNotFoundError:
        _cache.pop(str(directory), None)
        return None
    key = str(directory)
    hit = _cache.get(key)
    if hit is not None and hit[0] == stamp:
        return hit[1]
    label = quote(str(path))
    if stamp[0] > _LEDGER_MAX:
        raise OutputError(f"{label}: {stamp[0]} bytes, more than a ledger of the package "
                          "holds; choose another --output")
    try:
        with open(path, "rb") as fh:
            text = fh.read(_LEDGER_MAX + 1).decode("utf-8")
    except UnicodeError:
        raise OutputError(f"{label}: not UTF-8 text; choose another --output") from None
    names = set()
    lines = text.split("\n")
    if lines[-1] == "":
        lines.pop()  # the newline that ends every entry
    for k, line in enumerate(lines, start=1):
        if (not line or line in (".", "..") or "/" in line or "\\" in line or "\0" in line
                or line in _OWN or len(line.encode("utf-8")) > 255):
            raise OutputError(f"{label}: line {k} = {quote(line[:80])} is not a file name of "
                              "this directory; choose another --output")
        names.add(line)
    _cache[key] = (stamp, names)
    return names


def _append(directory, names, new):
    path = Path(directory) / LEDGER
    try:
        linked = os.lstat(path).st_nlink > 1
    except FileNotFoundError:
        linked = False
    if linked:  # opening a run rewrites a linked ledger (outdir.rewrite_ledger): linked since
        raise OutputError(f"{quote(str(path))}: is a hard link to another file; it is not "
                          "written through, choose another --output")
    with open(path, "a+b") as fh:
        end = fh.seek(0, os.SEEK_END)
        lead = b""
        if end:  # an append cut short by a kill leaves no newline: end that line first
            fh.seek(end - 1)
            lead = b"" if fh.read(1) == b"\n" else b"\n"
        fh.write(lead + "".join(n + "\n" for n in new).encode("utf-8"))
        fh.flush()
    names.update(new)
    _cache[str(directory)] = (_stamp(path), names)


def _names(directory):
    """The ledger's names; without a ledger, none.

    A directory without a ledger holds nothing the package can show it wrote:
    its ledger was removed, or it is from a version before the ledger.  No
    file is adopted by its name (a user's ``*.png`` there is not ours), so an
    overwrite or a resume there is refused while files named like outputs are
    in it.
    """
    names = listed(directory)
    return set() if names is None else names


def claim(path):
    """Record ``path`` as the package's before it is put in place (see the module docstring).

    Raises
    ------
    OutputError
        ``path`` exists in a marked directory and is not in its ledger.
    WriteError
        The ledger cannot be written.
    """
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    name = path.name
    if name in _OWN or _TEMPORARY.fullmatch(name) or not os.path.lexists(directory / MARKER):
        return  # the package's own files, its temporary files (made by mkstemp), or not ours
    try:
        names = _names(directory)
        if name in names:
            return
        if os.path.lexists(path):
            raise OutputError(f"{quote(str(path))}: exists and was not written by "
                              f"fipy-granular (it is not in {LEDGER}); it is left as it is: "
                              "move it away or choose another --output")
        _append(directory, names, [name])
    except OSError as exc:
        raise WriteError(f"write {path}: the ledger {LEDGER} could not be updated: "
                         f"{describe_oserror(exc)}; nothing was replaced") from None


def unlisted(directory, patterns):
    """Entries of ``directory`` named like an output that the ledger does not list.

    Directories too: the run would fail on one when it writes that output.
    """
    names = _names(directory)
    return sorted(n for n in os.listdir(directory)
                  if n not in _OWN and n not in names and _named_like_output(n, patterns)
                  and not _is_temporary(n, patterns))


def temporaries(directory, patterns):
    """The package's temporary files in ``directory`` (left by a kill): safe to remove."""
    return sorted(n for n in os.listdir(directory) if _is_temporary(n, patterns)
                  and stat.S_ISREG(os.lstat(Path(directory) / n).st_mode))


def removable(directory, patterns):
    """What an overwrite may remove: listed files named like an output, and temporary files."""
    names = _names(directory)
    out = []
    for n in sorted(os.listdir(directory)):
        if n in _OWN:
            continue
        if (n in names and _named_like_output(n, patterns)) or _is_temporary(n, patterns):
            out.append(n)
    return out


def forget(directory):
    """Drop the cached ledger of ``directory`` (after it was rewritten)."""
    _cache.pop(str(directory), None)
