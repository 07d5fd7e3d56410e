"""Checkpoints: the whole state of a run in one ``.npz``, written atomically.

:func:`save_checkpoint` writes through :func:`~fipy_granular.io.atomic.atomic_write_bytes`
and re-opens the temporary file (its member list) before the rename.

A checkpoint read on resume is untrusted input: compiled kernels index
arrays with its ``top`` column, so a crafted file could make them write
outside their arrays.  :func:`load_checkpoint` with a ``spec``
(``{name: (shape, kind, lo, hi)}``, e.g. :meth:`fipy_granular.silo.Silo.state_spec`) checks
the file size, the zip members, each ``.npy`` header (shape and dtype, read
before any array data), then finiteness and bounds
(:func:`fipy_granular.errors.check_state`); every failure is a
:class:`CheckpointError` with one line.
"""

import io
import json
import math
import os
import stat
import zipfile
import zlib
from pathlib import Path

import numpy as np
from numpy.lib import format as npy_format

from ..errors import CheckpointError, check_state, quote
from .atomic import atomic_write_bytes
from .names import describe_oserror

__all__ = ["save_checkpoint", "load_checkpoint", "CheckpointError", "CHECKPOINT_MAX_BYTES",
           "META_MAX_CHARS"]

#: the largest checkpoint :func:`load_checkpoint` opens unless told otherwise
CHECKPOINT_MAX_BYTES = 2 * 2**30

#: the longest ``_meta`` JSON text, in characters (numpy stores 4 bytes per character)
META_MAX_CHARS = 2**20

_HEADER_MAX = 10000
_KINDS = {"f": np.dtype(np.float64), "i": np.dtype(np.int64)}
_KEEP = "the last good checkpoint is kept"


class _Preallocated:
    """A seekable file object writing into one preallocated byte array (the zip's output).

    :func:`save_checkpoint` builds its ``.npz`` here: the array data is copied once, from
    the state's arrays into this buffer (``np.savez`` into a ``BytesIO`` copies each array
    twice more and regrows the buffer as it goes).
    """

    def __init__(self, size):
        self.buf = np.empty(size, dtype=np.uint8)
        self.pos = 0
        self.end = 0

    def write(self, data):
        view = memoryview(data).cast("B")
        n = view.nbytes
        if self.pos + n > self.buf.size:  # never with the size below; grown, not lost
            self.buf = np.concatenate([self.buf, np.empty(self.pos + n, dtype=np.uint8)])
        self.buf[self.pos: self.pos + n] = np.frombuffer(view, dtype=np.uint8)
        self.pos += n
        self.end = max(self.end, self.pos)
        return n

    def tell(self):
        return self.pos

    def seek(self, offset, whence=0):
        self.pos = offset if whence == 0 else (self.pos + offset if whence == 1
                                               else self.end + offset)
        return self.pos

    def seekable(self):
        return True

    def flush(self):
        pass

    def data(self):
        return self.buf[: self.end]


def _npz(arrays):
    """The ``.npz`` of ``arrays`` (what ``np.savez`` writes: one stored ``.npy`` member per
    array, ZIP64), as a uint8 array."""
    arrays = {k: a if a.flags.c_contiguous else a.copy(order="C") for k, a in arrays.items()}
    out = _Preallocated(sum(a.nbytes + 1024 for a in arrays.values()) + 4096)
    with zipfile.ZipFile(out, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
        for key, a in arrays.items():
            header = io.BytesIO()
            npy_format.write_array_header_1_0(header, npy_format.header_data_from_array_1_0(a))
            with zf.open(key + ".npy", "w", force_zip64=True) as fh:
                fh.write(header.getvalue())
                fh.write(a.tobytes() if a.ndim == 0 or a.dtype.kind == "U" else a.reshape(-1))
    return out.data()


def save_checkpoint(path, state, meta):
    """Write ``state`` (arrays and numbers) and ``meta`` (JSON-able) to ``path``.

    The file is a ``.npz`` (read by :func:`load_checkpoint`, or ``np.load``) built in one
    buffer (:func:`_npz`); after the write it is read back and compared with that buffer,
    byte for byte, and its member list checked, before it replaces the old checkpoint.

    Raises
    ------
    WriteError
        The write failed (disk full, read-only...); the previous checkpoint is kept.
    """
    path = Path(path)
    names = {"_meta", *state}
    data = _npz({"_meta": np.array(json.dumps(meta)),
                 **{k: np.asarray(v) for k, v in state.items()}})

    def verify(tmp):
        try:
            with np.load(tmp, allow_pickle=False) as npz:
                files = set(npz.files)
            same = _same_bytes(tmp, data)
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            return f"re-reading it failed ({' '.join(str(exc).split())})"
        if files != names:
            return f"it holds {sorted(files)}, not {sorted(names)}"
        if not same:
            return "what was read back differs from what was written"
        return None

    atomic_write_bytes(path, data, verify=verify, keep=_KEEP)


def _same_bytes(path, data, chunk=1 << 23):
    """Whether the file ``path`` holds exactly the bytes ``data`` (read in chunks)."""
    if os.path.getsize(path) != data.size:
        return False
    got = np.empty(min(chunk, data.size), dtype=np.uint8)
    with open(path, "rb", buffering=0) as fh:
        pos = 0
        while pos < data.size:
            n = fh.readinto(memoryview(got)[: min(chunk, data.size - pos)])
            if not n or not np.array_equal(got[:n], data[pos: pos + n]):
                return False
            pos += n
    return True


def _fail(path, reason):
    raise CheckpointError(f"{path.name}: {reason}")


def _read_header(zf, info, path, key):
    """``(shape, fortran_order, dtype, data offset)`` of a member, from its header only."""
    with zf.open(info) as fh:
        try:
            version = npy_format.read_magic(fh)
        except ValueError:
            _fail(path, f"member {key + '.npy'!r} is not a .npy array")
        readers = {(1, 0): npy_format.read_array_header_1_0,
                   (2, 0): npy_format.read_array_header_2_0}
        if version not in readers:
            _fail(path, f"array {key!r} has .npy format version {version}, expected 1.0 or 2.0")
        try:
            shape, fortran, dtype = readers[version](fh, max_header_size=_HEADER_MAX)
        except (ValueError, TypeError, SyntaxError) as exc:
            _fail(path, f"array {key!r} has an invalid .npy header "
                        f"({' '.join(str(exc).split())[:60]})")
        offset = fh.tell()
    if not isinstance(dtype, np.dtype):
        _fail(path, f"array {key!r} has no valid dtype")
    return tuple(shape), fortran, dtype, offset


def _read_member(zf, info, path, key, expect_shape=None, expect_dtype=None, max_data=None):
    """The array of one member, its header checked before its data is read."""
    shape, _fortran, dtype, offset = _read_header(zf, info, path, key)
    if dtype.hasobject:
        _fail(path, f"array {key!r} has object dtype {quote(str(dtype))}; refused")
    if dtype.names is not None or dtype.subdtype is not None:
        _fail(path, f"array {key!r} has structured dtype {quote(str(dtype))}; refused")
    if expect_dtype is not None:
        if dtype.kind != expect_dtype.kind or dtype.itemsize != expect_dtype.itemsize:
            _fail(path, f"array {key!r} has dtype {dtype.str!r}, expected {expect_dtype.name}")
    if expect_shape is not None:
        if len(shape) != len(expect_shape) or any(
                e is not None and s != e for s, e in zip(shape, expect_shape)):
            _fail(path, f"array {key!r} has shape {shape}, expected {tuple(expect_shape)}")
    nbytes = math.prod(shape) * dtype.itemsize
    if max_data is not None and nbytes > max_data:
        _fail(path, f"array {key!r} would be {nbytes} bytes, more than {max_data}")
    if info.file_size != offset + nbytes:
        _fail(path, f"array {key!r} holds {info.file_size - offset} bytes of data, its header "
                    f"says {nbytes}")
    with zf.open(info) as fh:
        arr = npy_format.read_array(fh, allow_pickle=False, max_header_size=_HEADER_MAX)
    if arr.shape != shape:
        _fail(path, f"array {key!r} is truncated")
    return arr


def _decode_meta(path, arr):
    if arr.shape != () or arr.dtype.kind != "U":
        _fail(path, f"_meta is a {arr.dtype.str!r} array of shape {arr.shape}, expected a "
                    "0-d unicode string")
    try:
        meta = json.loads(str(arr))
    except (ValueError, RecursionError) as exc:
        _fail(path, f"_meta is not JSON ({' '.join(str(exc).split())[:80]})")
    if not isinstance(meta, dict):
        _fail(path, f"_meta is JSON {type(meta).__name__}, expected an object")
    return meta


def load_checkpoint(path, spec=None, max_bytes=None):
    """Return ``(state, meta)`` from a checkpoint written by :func:`save_checkpoint`.

    Parameters
    ----------
    path : str or Path
        The ``.npz`` (untrusted).
    spec : dict, optional
        ``{name: (shape, kind, lo, hi)}``: ``shape`` a tuple (``()`` for a
        scalar; ``None`` entries match any length), ``kind`` ``'f'``
        (float64) or ``'i'`` (int64), ``lo``/``hi`` inclusive bounds or
        ``None``.  The checkpoint must hold exactly these arrays and
        ``_meta``; headers are checked before data is read, then values
        (finite, within bounds).  Without it any non-object arrays are read,
        and ``t`` and ``steps`` must be there.
    max_bytes : int, optional
        Larger files are refused (default :data:`CHECKPOINT_MAX_BYTES`).

    Returns
    -------
    state : dict
        Arrays by name; ``t`` and ``steps`` as Python scalars.
    meta : dict
        The decoded ``_meta`` JSON object.

    Raises
    ------
    CheckpointError
        One line naming the file and the reason.
    """
    path = Path(path)
    max_bytes = CHECKPOINT_MAX_BYTES if max_bytes is None else int(max_bytes)
    if spec is not None:
        _check_spec(spec)
    try:
        st = os.stat(path)
    except OSError as exc:
        _fail(path, f"cannot be read: {describe_oserror(exc)}")
    if not stat.S_ISREG(st.st_mode):
        _fail(path, "not a regular file")
    if st.st_size > max_bytes:
        _fail(path, f"{st.st_size} bytes, larger than the limit of {max_bytes}; refused")
    try:
        with open(path, "rb") as fh, zipfile.ZipFile(fh) as zf:
            return _load(path, zf, spec, max_bytes)
    except CheckpointError:
        raise
    except zipfile.BadZipFile as exc:
        _fail(path, f"not a valid zip/npz file ({' '.join(str(exc).split())[:80]})")
    except (OSError, EOFError) as exc:
        _fail(path, f"unreadable ({describe_oserror(exc) if isinstance(exc, OSError) else exc})")
    except (ValueError, TypeError, KeyError, IndexError, OverflowError, MemoryError,
            NotImplementedError, RuntimeError, UnicodeError, SyntaxError, zlib.error) as exc:
        _fail(path, f"unreadable ({type(exc).__name__}: {' '.join(str(exc).split())[:80]})")


def _check_spec(spec):
    for key, entry in spec.items():
        try:
            shape, kind, _lo, _hi = entry
            ok = kind in _KINDS and all(e is None or int(e) >= 0 for e in shape)
        except (TypeError, ValueError):
            ok = False
        if not ok or key == "_meta" or not isinstance(key, str):
            raise ValueError(f"spec[{key!r}] = {entry!r}: expected (shape, 'f' or 'i', lo, hi)")


def _load(path, zf, spec, max_bytes):
    infos = zf.infolist()
    names = [i.filename for i in infos]
    if len(set(names)) != len(names):
        _fail(path, "the zip has duplicate members")
    for info in infos:
        if not info.filename.endswith(".npy") or "/" in info.filename or "\\" in info.filename:
            _fail(path, f"unexpected member {quote(info.filename)}")
    total = sum(i.file_size for i in infos)
    if total > max_bytes:
        _fail(path, f"its members unpack to {total} bytes, more than the limit of {max_bytes}")
    by_key = {i.filename[:-4]: i for i in infos}
    if "_meta" not in by_key:
        _fail(path, "no _meta member")
    if spec is not None:
        expected = set(spec) | {"_meta"}
        missing = sorted(expected - set(by_key))
        extra = sorted(set(by_key) - expected)
        if missing:
            _fail(path, f"missing array {missing[0]!r}" + (f" (and {len(missing) - 1} more)"
                                                           if len(missing) > 1 else ""))
        if extra:
            _fail(path, f"unexpected array {quote(extra[0])}" + (f" (and {len(extra) - 1} more)"
                                                                 if len(extra) > 1 else ""))
        # every header first, before any array data is read
        for key, info in by_key.items():
            if key == "_meta":
                continue
            shape, kind = spec[key][0], spec[key][1]
            h_shape, _, dtype, _ = _read_header(zf, info, path, key)
            if dtype.hasobject:
                _fail(path, f"array {key!r} has object dtype; refused")
            want = _KINDS[kind]
            if dtype.kind != want.kind or dtype.itemsize != want.itemsize:
                _fail(path, f"array {key!r} has dtype {dtype.str!r}, expected {want.name}")
            if len(h_shape) != len(shape) or any(e is not None and s != e
                                                 for s, e in zip(h_shape, shape)):
                _fail(path, f"array {key!r} has shape {h_shape}, expected {tuple(shape)}")
    meta_arr = _read_member(zf, by_key["_meta"], path, "_meta", expect_shape=(),
                            max_data=4 * META_MAX_CHARS)
    if meta_arr.dtype.kind != "U":
        _fail(path, f"_meta has dtype {meta_arr.dtype.str!r}, expected a unicode string")
    meta = _decode_meta(path, meta_arr)
    state = {}
    for key, info in by_key.items():
        if key == "_meta":
            continue
        if spec is None:
            arr = _read_member(zf, info, path, key)
        else:
            shape, kind = spec[key][:2]
            arr = _read_member(zf, info, path, key, expect_shape=shape,
                               expect_dtype=_KINDS[kind])
            arr = arr.astype(_KINDS[kind], copy=False)  # native byte order
        state[key] = arr
    if spec is not None:
        check_state(state, spec, where=path.name)  # finite, within bounds
    required = ("t", "steps") if spec is None else tuple(k for k in ("t", "steps") if k in spec)
    for k in required:
        if k not in state:
            _fail(path, f"missing array {k!r}")
        if state[k].shape != ():
            _fail(path, f"array {k!r} has shape {state[k].shape}, expected ()")
        state[k] = state[k].item()
    return state, meta
