"""ParaView time series of a silo run.

Each frame writes ``deposit_NNNNN.vti`` (the cross-section: cell arrays
``phi1, phi2, fill, t_laid, volume1, volume2, floor``; ``floor`` is the
fraction of a cell below the silo floor, and ``fill`` is NaN inside it)
and ``surface_NNNNN.vtp`` (a line along the static surface with point arrays
``h, R1, R2, theta, phi1``), then rewrites ``deposit.pvd`` and
``surface.pvd`` from the frame times held in memory.

Every file is serialised in memory, written to a unique temporary file,
flushed, ``fsync``-ed, verified (it ends with ``</VTKFile>``) and renamed
(:mod:`fipy_granular.io.atomic`): a full disk or a read-only directory raises
:class:`~fipy_granular.errors.WriteError` and leaves the last good frame and
``.pvd`` files as they were, so ParaView still opens the series.

Output at lab scale (docs/model.md, "Output"): ``silo_datasets(silo,
precision="float32", fields="lab")`` writes only ``phi1, fill, t_laid`` in
float32 (``phi2 = 1 - phi1`` is redundant, ``floor`` constant, the volumes
are in the checkpoint, exact), a quarter of today's frame after compression;
``VTKSeries(..., precision=, fields=, compressor=, level=)`` passes them on
(``compressor`` zlib, lz4, lzma or none).  The defaults write today's frame
byte for byte.  For a single file per run see :mod:`fipy_granular.io.xdmf`.

A resumed run passes the frame times it kept in its checkpoint
(``VTKSeries(directory, frames=...)``); the ``.pvd`` on disk is never parsed
on resume.  :func:`read_pvd` reads a collection for users and tests, and
refuses hostile files (:class:`~fipy_granular.errors.CheckpointError`).
"""

import math
import re
from pathlib import Path

import numpy as np

from ..errors import CheckpointError, ParameterError, WriteError, quote
from .atomic import atomic_write_bytes, atomic_write_text, describe_oserror

__all__ = ["VTKSeries", "read_pvd", "atomic_write_text", "atomic_write_bytes", "silo_datasets",
           "serialize_dataset", "deposit_arrays", "surface_dataset", "check_fields",
           "check_compression", "PVD_MAX_BYTES", "SILO_FIELDS", "LAB_FIELDS", "COMPRESSORS",
           "PRECISIONS"]

#: the largest ``.pvd`` that :func:`read_pvd` reads
PVD_MAX_BYTES = 16 * 2**20

#: the most frames a series holds (a bound on an untrusted frame list)
MAX_FRAMES = 10**6

_KEEP = "the last good frame, checkpoint and .pvd are kept"
_STEM = re.compile(r"^[A-Za-z][A-Za-z0-9_-]{0,63}$")
_WRITERS = {"vti": "vtkXMLImageDataWriter", "vtp": "vtkXMLPolyDataWriter",
            "vtu": "vtkXMLUnstructuredGridWriter", "vts": "vtkXMLStructuredGridWriter",
            "vtr": "vtkXMLRectilinearGridWriter"}


def _pvd_text(frames):
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for t, name in frames:
        lines.append(f'    <DataSet timestep="{t!r}" group="" part="0" file="{name}"/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    return "\n".join(lines)


def _plain_name(name):
    return (isinstance(name, str) and name not in ("", ".", "..") and ".." not in name
            and "/" not in name and "\\" not in name and "\x00" not in name
            and not name.startswith("~") and len(name) <= 255)


def read_pvd(path, max_bytes=PVD_MAX_BYTES):
    """The ``(time, file name)`` pairs of a ``.pvd`` collection.

    The file is untrusted: at most ``max_bytes``, no DOCTYPE or ENTITY
    declarations (XML bombs, external entities), a ``VTKFile`` root whose
    ``DataSet`` elements each carry a finite ``timestep`` and a plain
    ``file`` name (no directory, no ``..``).  Anything else raises
    :class:`CheckpointError` with one line.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise CheckpointError(f"{path}: cannot be read: {describe_oserror(exc)}") from None
    if len(data) > max_bytes:
        raise CheckpointError(f"{path}: larger than {max_bytes} bytes; not a series written "
                              "by fipy_granular")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise CheckpointError(f"{path}: not UTF-8 text; not a series written by fipy_granular") \
            from None
    if "\x00" in text:
        raise CheckpointError(f"{path}: holds NUL characters; not a series written by "
                              "fipy_granular")
    upper = text.upper()
    if "<!DOCTYPE" in upper or "<!ENTITY" in upper:
        raise CheckpointError(f"{path}: has a DOCTYPE or ENTITY declaration; refused")

    from xml.parsers import expat

    def refuse(*_args):
        raise ValueError("a DOCTYPE or ENTITY declaration")

    elements = []
    parser = expat.ParserCreate()
    parser.StartDoctypeDeclHandler = refuse  # a second line of defence
    parser.EntityDeclHandler = refuse
    parser.ExternalEntityRefHandler = refuse
    parser.StartElementHandler = lambda tag, attrs: elements.append((tag, attrs))
    try:
        parser.Parse(data, True)
    except (expat.ExpatError, ValueError) as exc:
        raise CheckpointError(f"{path}: not well-formed XML ({' '.join(str(exc).split())})") \
            from None
    if not elements or elements[0][0] != "VTKFile":
        tag = elements[0][0] if elements else None
        raise CheckpointError(f"{path}: the root element is {quote(tag)}, not 'VTKFile'")
    frames = []
    for tag, attrs in elements[1:]:
        if tag == "Collection":
            continue
        if tag != "DataSet":
            raise CheckpointError(f"{path}: unexpected element {quote(tag)}; only DataSet "
                                  "elements are read")
        text, name = attrs.get("timestep"), attrs.get("file")
        try:
            t = float(text)
        except (TypeError, ValueError):
            raise CheckpointError(f"{path}: DataSet timestep = {quote(text)}: not a number") \
                from None
        if not math.isfinite(t):
            raise CheckpointError(f"{path}: DataSet timestep = {quote(text)}: not finite")
        if not _plain_name(name):
            raise CheckpointError(f"{path}: DataSet file = {quote(name)}: not a plain file name "
                                  "in the series directory")
        frames.append((t, name))
    return frames


def _check_frames(frames):
    """The frame times of a checkpoint (untrusted) as a list of floats, or CheckpointError."""
    if frames is None:
        return []
    if isinstance(frames, (str, bytes, dict)) or not hasattr(frames, "__iter__"):
        raise CheckpointError(f"frames = {quote(frames)}: not a list of frame times")
    out = []
    for t in frames:
        if len(out) >= MAX_FRAMES:
            raise CheckpointError(f"frames: more than {MAX_FRAMES} frame times")
        if isinstance(t, bool) or not isinstance(t, (int, float, np.integer, np.floating)):
            raise CheckpointError(f"frames: frame time {quote(t)} is not a number")
        t = float(t)
        if not math.isfinite(t):
            raise CheckpointError(f"frames: frame time {quote(t)} is not finite")
        if out and t < out[-1]:
            raise CheckpointError(f"frames: frame times are not increasing ({out[-1]!r} then "
                                  f"{t!r})")
        out.append(t)
    return out


#: the compressors of :func:`serialize_dataset` (``"zlib"`` is today's default)
COMPRESSORS = ("zlib", "lz4", "lzma", "none")

#: the cell arrays of a deposit frame, in the order they are written
SILO_FIELDS = ("phi1", "phi2", "fill", "t_laid", "volume1", "volume2", "floor")

#: the arrays a large run needs for viewing: ``phi2 = 1 - phi1`` is redundant,
#: ``volume1, volume2`` are in the checkpoint (exact), ``floor`` is constant and
#: ``fill`` is NaN where the floor is (docs/model.md, "Output")
LAB_FIELDS = ("phi1", "fill", "t_laid")

#: the arrays meant only for viewing: written in the requested precision
VIEW_FIELDS = frozenset({"phi1", "phi2", "fill", "t_laid", "floor"})

PRECISIONS = ("float64", "float32")


def check_compression(compressor="zlib", level=None):
    """``(compressor, level)`` checked: a compressor of :data:`COMPRESSORS`, a level 1..9 or None.

    Raises
    ------
    ParameterError
        One line naming the parameter and its value.
    """
    if compressor not in COMPRESSORS:
        raise ParameterError(f"compressor = {quote(compressor)}: one of {', '.join(COMPRESSORS)}")
    if level is not None:
        if isinstance(level, bool) or not isinstance(level, (int, np.integer)) \
                or not 1 <= level <= 9:
            raise ParameterError(f"level = {quote(level)}: an integer from 1 to 9 (or None for "
                                 "the compressor's default)")
        level = int(level)
    return compressor, level


def serialize_dataset(dataset, ext, compressor="zlib", level=None):
    """A VTK dataset as the bytes of a binary, compressed XML file of kind ``ext``.

    Parameters
    ----------
    dataset : vtkDataSet
        What to write.
    ext : str
        ``"vti"``, ``"vtp"``, ``"vtu"``, ``"vts"`` or ``"vtr"``.
    compressor : str
        ``"zlib"`` (default, as always), ``"lz4"`` (faster, larger), ``"lzma"``
        (smaller, slower) or ``"none"``; every one is read by ParaView.
    level : int, optional
        Compression level 1..9; ``None`` keeps VTK's default (5).
    """
    import vtkmodules.vtkIOXML as xml
    compressor, level = check_compression(compressor, level)
    try:
        writer = getattr(xml, _WRITERS[ext])()
    except KeyError:
        raise ValueError(f"ext = {ext!r}: one of {sorted(_WRITERS)}") from None
    writer.SetInputData(dataset)
    writer.SetDataModeToBinary()
    {"zlib": writer.SetCompressorTypeToZLib, "lz4": writer.SetCompressorTypeToLZ4,
     "lzma": writer.SetCompressorTypeToLZMA, "none": writer.SetCompressorTypeToNone}[compressor]()
    if level is not None and compressor != "none":
        writer.SetCompressionLevel(level)
    writer.WriteToOutputStringOn()
    ok = writer.Write()
    text = writer.GetOutputString()
    if not ok or not text:
        raise RuntimeError(f"the VTK writer failed (error code {writer.GetErrorCode()})")
    return text.encode("utf-8", "surrogateescape") if isinstance(text, str) else bytes(text)


def check_fields(precision="float64", fields=None):
    """``(precision, fields)`` checked: one of :data:`PRECISIONS`, names of :data:`SILO_FIELDS`.

    ``fields=None`` gives all of :data:`SILO_FIELDS`; ``"lab"`` gives
    :data:`LAB_FIELDS`.  Raises :class:`ParameterError` with one line.
    """
    if precision not in PRECISIONS:
        raise ParameterError(f"precision = {quote(precision)}: one of {', '.join(PRECISIONS)}")
    if fields is None:
        return precision, SILO_FIELDS
    if fields == "lab":
        return precision, LAB_FIELDS
    if isinstance(fields, (str, bytes)) or not hasattr(fields, "__iter__"):
        raise ParameterError(f"fields = {quote(fields)}: a list of names from "
                             f"{', '.join(SILO_FIELDS)}, or 'lab'")
    fields = tuple(fields)
    bad = [f for f in fields if f not in SILO_FIELDS]
    if bad or not fields or len(set(fields)) != len(fields):
        raise ParameterError(f"fields = {quote(list(fields))}: distinct names from "
                             f"{', '.join(SILO_FIELDS)} (at least one)")
    return precision, fields


def deposit_arrays(silo, precision="float64", fields=None):
    """The cell arrays of a deposit frame: ``{name: (ny, nx) array}`` in :data:`SILO_FIELDS` order.

    Arrays of :data:`VIEW_FIELDS` are cast to ``precision``; ``volume1`` and
    ``volume2`` stay float64 (they are volumes summed by analysis); the
    checkpoint keeps the exact state either way.
    """
    precision, fields = check_fields(precision, fields)
    all_fields = silo.deposit.fields()
    out = {}
    for name in SILO_FIELDS:
        if name in fields:
            arr = np.ascontiguousarray(all_fields[name])
            if name in VIEW_FIELDS and precision != "float64":
                arr = arr.astype(precision)
            out[name] = arr
    return out


def silo_datasets(silo, precision="float64", fields=None):
    """The frame of a silo: ``{"deposit": (ImageData, "vti"), "surface": (PolyData, "vtp")}``.

    Parameters
    ----------
    silo : Silo
        The model.
    precision : {"float64", "float32"}
        The type of the viewing arrays (``phi1, phi2, fill, t_laid, floor``);
        float32 halves them and keeps 7 significant digits, far below what a
        picture shows.  ``volume1, volume2`` and the surface line stay float64.
    fields : sequence of str or "lab", optional
        The deposit arrays to write (default all of :data:`SILO_FIELDS`, as
        always); ``"lab"`` is :data:`LAB_FIELDS`.

    The defaults give today's frame exactly: seven float64 arrays.
    """
    import pyvista as pv
    dep = silo.deposit
    arrays = deposit_arrays(silo, precision, fields)
    grid = pv.ImageData(dimensions=(dep.nx + 1, dep.ny + 1, 1), spacing=(dep.dx, dep.dy, 1.0),
                        origin=(0.0, 0.0, 0.0))
    for name, arr in arrays.items():
        grid.cell_data[name] = arr.ravel()  # x fastest, row 0 = floor
    grid.field_data["time"] = np.array([silo.t])
    return {"deposit": (grid, "vti"), "surface": surface_dataset(silo)}


def surface_dataset(silo):
    """The surface line of a silo frame: ``(PolyData, "vtp")``; arrays ``h, R1, R2, theta, phi1``.

    Always float64 (``nx`` values: nothing to save).  A run writing its
    deposit as XDMF writes this with ``VTKSeries.write_datasets(t, {"surface":
    surface_dataset(silo)})``.
    """
    import pyvista as pv
    pts = np.column_stack([silo.x, silo.h, np.zeros(silo.nx)])
    line = pv.lines_from_points(pts)
    for name in ("h", "R1", "R2", "theta", "phi1"):
        line.point_data[name] = np.asarray(getattr(silo, name), dtype=float)
    line.field_data["time"] = np.array([silo.t])
    return line, "vtp"


class VTKSeries:
    """Frames of a run in ``directory`` (created if needed).

    Parameters
    ----------
    directory : str or Path
        Where the frames and ``<stem>.pvd`` collections go.
    frames : list of float, optional
        The times of the frames already written (a resumed run keeps them in
        its checkpoint).  Frames at or after the time of the next write are
        dropped then, and re-written (a run resumed from an earlier
        checkpoint).  The ``.pvd`` on disk is never read.
    precision, fields : optional
        What :meth:`write` puts in a silo frame (:func:`silo_datasets`;
        default: today's seven float64 arrays).
    compressor, level : optional
        The compression of every file (:func:`serialize_dataset`; default
        zlib at VTK's level 5, as always).

    Attributes
    ----------
    frames : list of float
        The frame times of the series, in order.
    """

    def __init__(self, directory, frames=None, precision="float64", fields=None,
                 compressor="zlib", level=None):
        self.directory = Path(directory)
        self.precision, self.fields = check_fields(precision, fields)
        self.compressor, self.level = check_compression(compressor, level)
        self.frames = _check_frames(frames)
        self._kinds = {}
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise WriteError(f"create {self.directory}: {describe_oserror(exc)}") from None

    def write(self, silo):
        """Write the current state of ``silo`` as the next frame; returns ``{stem: file name}``."""
        return self.write_datasets(silo.t, silo_datasets(silo, self.precision, self.fields))

    def write_datasets(self, t, datasets):
        """Write ``datasets`` (``{stem: (dataset, ext)}``) as the frame at time ``t``.

        Each dataset goes to ``<stem>_NNNNN.<ext>``; then every ``<stem>.pvd``
        is rewritten.  Returns ``{stem: file name}``.

        Raises
        ------
        WriteError
            A file could not be written; the ``.pvd`` files and earlier
            frames are as before (a new frame file may be left, unlisted).
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t = {t!r}: a frame time must be finite")
        for stem, (_, ext) in datasets.items():
            if not _STEM.match(str(stem)) or ext not in _WRITERS:
                raise ValueError(f"dataset {stem!r} ({ext!r}): stems are plain names and the "
                                 f"kinds one of {sorted(_WRITERS)}")
        kept = [f for f in self.frames if f < t]
        k = len(kept)
        names = {}
        for stem, (data, ext) in datasets.items():
            name = f"{stem}_{k:05d}.{ext}"
            try:
                if (self.compressor, self.level) == ("zlib", None):
                    blob = serialize_dataset(data, ext)  # today's call, exactly
                else:
                    blob = serialize_dataset(data, ext, self.compressor, self.level)
            except (RuntimeError, MemoryError) as exc:
                raise WriteError(f"write {self.directory / name}: {exc}; {_KEEP}") from None
            atomic_write_bytes(self.directory / name, blob, keep=_KEEP)
            names[stem] = name
        frames = kept + [t]
        kinds = dict(self._kinds)
        kinds.update({stem: ext for stem, (_, ext) in datasets.items()})
        for stem, ext in kinds.items():
            atomic_write_text(self.directory / f"{stem}.pvd",
                              _pvd_text([(f, f"{stem}_{i:05d}.{ext}")
                                         for i, f in enumerate(frames)]), keep=_KEEP)
        self.frames = frames
        self._kinds = kinds
        return names


def series_for(writers, output, overwrite=False):
    """The :class:`VTKSeries` in ``output`` kept in the dict ``writers`` (a model's), so that
    later runs of the same model continue its series.

    The Python API follows the command line's rule
    (:class:`~fipy_granular.io.outdir.OutputDirectory`): ``output`` must be
    missing or empty, or, with ``overwrite``, the package's own (the
    package's files in it are removed first); a directory with other files,
    one a live run uses, or a file, is refused with
    :class:`~fipy_granular.errors.OutputError` before anything is written.
    The directory is marked and its lock is held while the model keeps the
    series (a CLI run or another model is refused there meanwhile).
    """
    key = str(Path(output).resolve())
    if key not in writers:
        from ..errors import OutputError
        from .outdir import OutputDirectory
        directory = OutputDirectory(output, "overwrite" if overwrite else "new", kind="run")
        try:
            directory.__enter__()  # refuses, or marks it and takes its lock (kept)
        except OutputError as exc:
            text = (str(exc).replace("give --overwrite to replace it or --resume to continue "
                                     "it", "pass overwrite=True to replace it")
                    .replace("--overwrite cannot help", "overwrite=True cannot help")
                    .replace("choose another --output", "choose another output"))
            raise OutputError(text) from None
        series = VTKSeries(output)
        series.directory_lock = directory  # held as long as the model keeps the series
        writers[key] = series
    return writers[key]
