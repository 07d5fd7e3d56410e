"""Output directories the package owns: a marker, a lock, and careful overwrites.

Every output directory the package creates gets :data:`MARKER`
(``.fipy-granular``, a small JSON file) first.  A directory is used only if
it does not exist, is empty, or carries the marker:

``mode="new"``
    the directory must not exist or be empty (a directory of the package's
    own with files in it needs ``overwrite`` or ``resume``);
``mode="overwrite"``
    it must not exist, be empty, or carry the marker; only the files the
    package wrote there (listed in its ledger, :mod:`.ledger`) and named like
    its outputs (:data:`RUN_PATTERNS`, and for sweeps :data:`SWEEP_PATTERNS`
    and the marked ``cases/*`` directories) are removed, anything else is
    left in place;
``mode="resume"``
    it must exist and carry the marker.

An overwrite or a resume is refused if the directory holds a file named
like an output that is not in the ledger (a user's file would otherwise be
replaced by the run).

:class:`OutputDirectory` also holds a :mod:`filelock` lock
(:data:`LOCK_NAME`) from ``__enter__`` to ``__exit__``, taken before
anything is removed or written: a second run in the same directory, an
overwrite or a resume of a live run is refused.  Every refusal is an
:class:`~fipy_granular.errors.OutputError` with one line, raised before
anything is written; a failing filesystem gives a
:class:`~fipy_granular.errors.WriteError`.
"""

import json
import os
import re
import stat
from pathlib import Path

from ..errors import OutputError, WriteError, quote
from .atomic import atomic_write_text
from .ledger import (RUN_PATTERNS, SWEEP_PATTERNS, forget, listed, removable, temporaries,
                     unlisted)
from .names import LEDGER, LOCK_NAME, MARKER, describe_oserror, read_marker

__all__ = ["OutputDirectory", "directory_state", "rewrite_ledger", "in_use"]

_KINDS = ("run", "sweep")
_MODES = ("new", "overwrite", "resume")
_FOREIGN = "not a fipy-granular output directory; --overwrite cannot help, choose another --output"


#: the temporary files of the marker and the ledger (``mkstemp``'s names, see
#: :func:`~fipy_granular.io.atomic.atomic_write_bytes`): a kill while they were written
_OWN_TEMPORARY = re.compile(r"\.(%s|%s)\.[a-z0-9_]{8}\.tmp" % (re.escape(MARKER),
                                                              re.escape(LEDGER)))


def _marker_temporaries(names):
    """The names of ``names`` that are temporary files of the marker or the ledger."""
    return sorted(n for n in names if _OWN_TEMPORARY.fullmatch(n))


def state_or_refusal(path):
    """:func:`directory_state` of an output ``path``, or a one-line :class:`OutputError` where
    it cannot be read (a name too long, a parent not searchable): what a sweep and a run look
    at before their :class:`OutputDirectory` (an OSError with the whole name before)."""
    try:
        return directory_state(path)
    except OSError as exc:
        raise OutputError(f"output {quote(str(path))}: {describe_oserror(exc)}; nothing was "
                          "written") from None


def directory_state(path):
    """``"missing"``, ``"file"``, ``"empty"``, ``"own"`` or ``"foreign"`` (reads only).

    A directory holding nothing but the lock file (and the marker and ledger) is empty.
    """
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        if os.path.lexists(path):
            return "file"  # a dangling symbolic link
        return "missing"
    except NotADirectoryError:
        return "file"
    if not stat.S_ISDIR(st.st_mode):
        return "file"
    entries = set(os.listdir(path)) - {LOCK_NAME}
    entries -= set(_marker_temporaries(entries))  # a kill while the marker was written
    if not entries or (MARKER in entries and entries <= {MARKER, LEDGER}
                       and read_marker(path) is not None):
        return "empty"
    return "own" if read_marker(path) is not None else "foreign"


def _version():
    try:
        from .. import __version__
        return __version__
    except ImportError:  # pragma: no cover
        return "unknown"


class OutputDirectory:
    """An output directory of the package, checked, locked and prepared (a context manager).

    Parameters
    ----------
    path : str or Path
        The directory.
    mode : {"new", "overwrite", "resume"}
        See the module docstring.
    kind : {"run", "sweep"}
        What the directory holds (written to the marker; decides what an
        overwrite removes).
    wait : float or None
        Seconds to wait for the lock of a directory in use (0: refuse at
        once; ``None``: wait as long as it takes).

    Attributes
    ----------
    path : Path
    removed : list of Path
        What an overwrite removed.

    ``__enter__`` checks the directory (refusing with :class:`OutputError`
    before writing anything), creates it if needed, takes the lock, checks
    again under the lock, removes the package's files (``overwrite``) and
    writes the marker; ``__exit__`` releases the lock.
    """

    def __init__(self, path, mode, kind="run", wait=0.0):
        if mode not in _MODES:
            raise ValueError(f"mode = {mode!r}: one of {_MODES}")
        if kind not in _KINDS:
            raise ValueError(f"kind = {kind!r}: one of {_KINDS}")
        if wait is not None and not wait >= 0:
            raise ValueError(f"wait = {wait!r}: seconds >= 0 or None")
        # the directory the OS will write to: "missing/../foreign" is "foreign", judged before
        # anything is created (a lexical parent that does not exist is never made)
        self.given = Path(path)
        self.path = Path(os.path.realpath(os.fspath(path)))
        self.mode = mode
        self.kind = kind
        self.wait = wait
        self.removed = []
        self._lock = None

    # ------------------------------------------------------------- checks
    def _label(self):
        text = f"output {quote(str(self.given))}"
        if os.path.normpath(os.path.abspath(self.given)) != str(self.path):
            text += f" (that is {quote(str(self.path))})"
        return text

    def check(self):
        """Refuse (:class:`OutputError`) a directory this mode may not use; writes nothing."""
        label = self._label()
        try:
            state = directory_state(self.path)
        except OSError as exc:  # a name too long, a directory not readable: one line
            raise OutputError(f"{label}: {describe_oserror(exc)}; nothing was written") from None
        if state == "file":
            raise OutputError(f"{label}: is a file, not a directory; choose another --output")
        if state == "foreign":
            raise OutputError(f"{label}: {_FOREIGN}")
        if self.mode == "resume":
            if state == "missing":
                raise OutputError(f"{label}: does not exist; nothing to resume")
            if state == "empty" and read_marker(self.path) is None:
                raise OutputError(f"{label}: is empty (a run stopped before it wrote "
                                  "anything); nothing to resume: run without --resume")
            if read_marker(self.path) is None:
                raise OutputError(f"{label}: {_FOREIGN}")
        if state in ("own", "empty") and read_marker(self.path) is not None:
            found = read_marker(self.path).get("kind", "run")
            if found != self.kind and state == "own":
                raise OutputError(f"{label}: holds a fipy-granular {quote(found)}, not a "
                                  f"{self.kind}; choose another --output")
        if self.mode == "new" and state == "own":
            self._refuse_if_in_use()  # "in use" says more than "give --overwrite"
            raise OutputError(f"{label}: holds an earlier fipy-granular {self.kind}; give "
                              "--overwrite to replace it or --resume to continue it")
        return state

    def _refuse_if_in_use(self):
        """OutputError if another process holds this (own) directory's lock; writes nothing new."""
        from filelock import FileLock, Timeout
        lock_path = self.path / LOCK_NAME
        if not lock_path.is_file():
            return
        probe = FileLock(str(lock_path), timeout=0)
        try:
            probe.acquire()
        except Timeout:
            raise OutputError(f"{self._label()}: is in use by another fipy-granular process "
                              f"(lock {lock_path}); wait for it or choose another --output") \
                from None
        except OSError:
            return
        probe.release()

    # -------------------------------------------------------------- locking
    def _acquire(self):
        from filelock import FileLock, Timeout
        lock_path = self.path / LOCK_NAME
        try:
            if not stat.S_ISREG(os.lstat(lock_path).st_mode):
                raise OutputError(f"{self._label()}: its lock {LOCK_NAME} is not a regular "
                                  "file (tampered with); choose another --output")
        except FileNotFoundError:
            pass
        except OSError as exc:
            raise WriteError(f"lock {lock_path}: {describe_oserror(exc)}; nothing was "
                             "written") from None
        lock = FileLock(str(lock_path), timeout=-1 if self.wait is None else self.wait)
        try:
            lock.acquire()
        except Timeout:
            raise OutputError(f"{self._label()}: is in use by another fipy-granular process "
                              f"(lock {lock_path}); wait for it or choose another --output") \
                from None
        except OSError as exc:
            raise WriteError(f"lock {lock_path}: {describe_oserror(exc)}; nothing was "
                             "written") from None
        self._lock = lock

    def _release(self):
        if self._lock is not None:
            try:
                self._lock.release()
            finally:
                self._lock = None

    # ------------------------------------------------------------- removal
    @staticmethod
    def _remove_matching(directory, patterns, removed):
        """Remove what the ledger lists and is named like an output, and temporary files."""
        for name in removable(directory, patterns):
            path = Path(directory) / name
            try:
                if stat.S_ISDIR(os.lstat(path).st_mode):
                    continue  # a directory named like a file of ours is not ours
                os.unlink(path)
            except FileNotFoundError:
                continue
            removed.append(path)
        rewrite_ledger(directory)

    def _remove_cases(self):
        cases = self.path / "cases"
        try:
            st = os.lstat(cases)
        except FileNotFoundError:
            return
        if not stat.S_ISDIR(st.st_mode):
            return
        from filelock import FileLock, Timeout
        for name in sorted(os.listdir(cases)):
            case = cases / name
            if not stat.S_ISDIR(os.lstat(case).st_mode) or read_marker(case) is None:
                continue  # not a case of ours: left in place
            lock_path = case / LOCK_NAME
            lock = FileLock(str(lock_path), timeout=0 if self.wait is None else self.wait)
            try:
                lock.acquire()
            except Timeout:
                raise OutputError(f"{self._label()}: case {quote(name)} is in use by another "
                                  f"fipy-granular process (lock {lock_path}); wait for it or "
                                  "choose another --output") from None
            emptied = False
            try:
                self._remove_matching(case, RUN_PATTERNS, self.removed)
                if set(os.listdir(case)) <= {MARKER, LOCK_NAME, LEDGER}:
                    # the case is gone: its marker, ledger and (held) lock go with it; safe
                    # since the sweep's own lock keeps every other sweep process out
                    for name_ in (LEDGER, MARKER, LOCK_NAME):
                        try:
                            os.unlink(case / name_)
                            self.removed.append(case / name_)
                        except FileNotFoundError:
                            pass
                    emptied = True
            finally:
                lock.release()
            if emptied:
                try:
                    os.rmdir(case)
                    self.removed.append(case)
                except OSError:
                    pass  # something new appeared in it: left in place
        try:
            os.rmdir(cases)
            self.removed.append(cases)
        except OSError:
            pass  # not empty: foreign entries are left in place

    # ------------------------------------------------------------ protocol
    def _write_marker(self):
        for name in _marker_temporaries(os.listdir(self.path)):  # left by a kill
            try:
                os.unlink(self.path / name)
                self.removed.append(self.path / name)
            except OSError:
                pass
        text = json.dumps({"written_by": "fipy_granular", "version": _version(),
                           "kind": self.kind, "ledger": True}) + "\n"
        atomic_write_text(self.path / MARKER, text, keep="nothing else was written")

    def __enter__(self):
        state = self.check()
        made = []  # what this call created: undone if the checks under the lock refuse
        try:
            if state == "missing":
                top = self.path
                while not os.path.lexists(top.parent) and top.parent != top:
                    top = top.parent
                self.path.mkdir(parents=True, exist_ok=True)
                made.append(top)
        except OSError as exc:
            raise WriteError(f"create {self.path}: {describe_oserror(exc)}") from None
        if not os.path.lexists(self.path / LOCK_NAME):
            made.insert(0, self.path / LOCK_NAME)
        self._acquire()
        try:
            state = self.check()  # again, under the lock: another process may have been here
            if state == "missing":  # removed between the mkdir and the lock
                raise OutputError(f"{self._label()}: disappeared while it was being opened")
            if self.mode in ("overwrite", "resume") and state == "own":
                patterns = RUN_PATTERNS if self.kind == "run" else SWEEP_PATTERNS
                foreign = unlisted(self.path, patterns)
                if foreign:
                    raise OutputError(
                        f"{self._label()}: {quote(foreign[0])}"
                        f"{f' and {len(foreign) - 1} more' if len(foreign) > 1 else ''} "
                        f"named like its output, not written by fipy-granular (not in "
                        f"{LEDGER}); move {'it' if len(foreign) == 1 else 'them'} away or "
                        "choose another --output")
            if self.mode == "resume" and state == "own":
                if _linked(self.path / LEDGER):  # a hard link to a file
                    rewrite_ledger(self.path)  # elsewhere: replaced, never written through
                # what a kill left half-written:
                for name in temporaries(self.path, RUN_PATTERNS if self.kind == "run"
                                        else SWEEP_PATTERNS):
                    try:
                        os.unlink(self.path / name)
                        self.removed.append(self.path / name)
                    except OSError:
                        pass
            if self.mode == "overwrite" and state == "own":
                try:
                    self._remove_matching(self.path, RUN_PATTERNS if self.kind == "run"
                                          else SWEEP_PATTERNS, self.removed)
                    if self.kind == "sweep":
                        self._remove_cases()
                except OSError as exc:
                    raise WriteError(f"overwrite {self.path}: {describe_oserror(exc)} "
                                     f"(removed {len(self.removed)} files)") from None
            if self.mode != "resume":
                self._write_marker()
        except BaseException as exc:
            if isinstance(exc, OutputError):  # refused: leave no trace of this call (the lock
                _undo(made[:1] if made and made[0].name == LOCK_NAME else [])  # goes while held)
            self._release()
            if isinstance(exc, OutputError):
                _undo([m for m in made if m.name != LOCK_NAME])
            raise
        return self

    def __exit__(self, *exc):
        self._release()
        return False

    @property
    def locked(self):
        """Whether this object holds the directory's lock."""
        return self._lock is not None and self._lock.is_locked


def in_use(path):
    """Whether another process holds the lock of the package's directory ``path`` (reads only)."""
    from filelock import FileLock, Timeout
    lock_path = Path(path) / LOCK_NAME
    if not stat.S_ISREG(os.lstat(lock_path).st_mode if os.path.lexists(lock_path) else 0):
        return False
    probe = FileLock(str(lock_path), timeout=0)
    try:
        probe.acquire()
    except Timeout:
        return True
    except OSError:
        return False
    probe.release()
    return False


def _undo(made):
    """Remove the lock file and the directories a refused ``__enter__`` created (if empty)."""
    for path in made:
        try:
            if path.name == LOCK_NAME:
                os.unlink(path)
            else:
                for sub in sorted(path.rglob("*"), reverse=True):  # only empty directories
                    sub.rmdir()
                path.rmdir()
        except OSError:
            pass  # something else is there now: left in place


def _linked(path):
    """Whether ``path`` is a file with more than one name (a hard link)."""
    try:
        return os.lstat(path).st_nlink > 1
    except FileNotFoundError:
        return False


def rewrite_ledger(directory):
    """The ledger cut to the listed names that still exist (after an overwrite removed files)."""
    directory = Path(directory)
    names = listed(directory)
    if names is None:
        return
    keep = sorted(n for n in names if os.path.lexists(directory / n))
    atomic_write_text(directory / LEDGER, "".join(n + "\n" for n in keep),
                      keep="the previous ledger is kept")
    forget(directory)
