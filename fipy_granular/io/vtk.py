"""ParaView time series: frames of VTK datasets and their ``.pvd`` collections.

A frame is ``{stem: (dataset, ext)}`` (what a model's ``frame_datasets()``
gives: the silo's ``deposit`` and ``surface``, the drum's ``bed`` ...); each
dataset goes to ``<stem>_NNNNN.<ext>``, then every ``<stem>.pvd`` is
rewritten from the frame times held in memory.  :func:`surface_line` is the
static surface of a column model as such a dataset (the 2-D silo's and the
cylinder's ``surface``), with the flow law's per-cell states when it has them.

Every file is serialised in memory, written to a unique temporary file,
flushed, ``fsync``-ed, verified (it ends with ``</VTKFile>``) and renamed
(:mod:`fipy_granular.io.atomic`): a full disk or a read-only directory raises
:class:`~fipy_granular.errors.WriteError` and leaves the last good frame and
``.pvd`` files as they were, so ParaView still opens the series.

``VTKSeries(..., scale=)`` multiplies every point's coordinates by ``scale``
(:func:`scale_points`: a run with ``run.coordinates = "physical"`` writes its
points in metres); the arrays and the times are written as given.
``VTKSeries(..., compressor=, level=)`` sets the compression (zlib, lz4,
lzma or none; the default is VTK's zlib at level 5).  For a series of one
mesh in HDF5 files see :mod:`fipy_granular.io.xdmf`.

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
from .atomic import atomic_write_bytes, atomic_write_text
from .names import describe_oserror

__all__ = ["VTKSeries", "read_pvd", "serialize_dataset", "check_compression", "series_for",
           "scale_points", "check_scale",
           "surface_line", "surface_arrays", "surface_line_bytes", "SURFACE_ARRAYS",
           "PVD_MAX_BYTES", "COMPRESSORS"]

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


def check_scale(scale):
    """``scale`` (the factor of the points' coordinates) as a float: finite and > 0, or
    :class:`ParameterError` with one line."""
    if isinstance(scale, bool) or not isinstance(scale, (int, float, np.integer, np.floating)) \
            or not (math.isfinite(scale) and scale > 0):
        raise ParameterError(f"scale = {quote(scale)}: the factor of the points' coordinates, "
                             "a finite number > 0")
    return float(scale)


def scale_points(dataset, scale):
    """``dataset`` with its points' coordinates times ``scale``; its arrays are shared.

    ``scale == 1`` gives ``dataset`` itself (the file as always, bit for bit).
    Otherwise a shallow copy: an ``ImageData`` gets its origin and spacing
    scaled (it stays an image), any other dataset its points (a new array), so
    the dataset passed in is not changed.  A physical run's series
    (``run.coordinates = "physical"``) is its grain-unit series with ``scale``
    the grain size in metres.
    """
    scale = check_scale(scale)
    if scale == 1.0:
        return dataset
    import pyvista as pv
    out = dataset.copy(deep=False)
    if isinstance(out, pv.ImageData):
        out.origin = tuple(float(o) * scale for o in dataset.origin)
        out.spacing = tuple(float(h) * scale for h in dataset.spacing)
    else:
        # new vtkPoints: the shallow copy shares the dataset's, which must stay as they are
        out.SetPoints(pv.vtk_points(np.asarray(dataset.points, dtype=float) * scale,
                                    deep=True))
    return out


#: the point arrays of a surface line (the frames of the 2-D silo and of the cylinder), in
#: the order they are written: the surface height, the rolling layers, the downhill angle
#: (radians) and the static surface's composition
SURFACE_ARRAYS = ("h", "R1", "R2", "theta", "phi1")


def surface_arrays(states=()):
    """The point arrays of a surface line whose flow law has the per-cell ``states``.

    :data:`SURFACE_ARRAYS`, then those of ``states`` (a flow law's
    :attr:`~fipy_granular.physics.flow.FlowLaw.cell_states`: ``"P1"``, the
    percolated small grains of the rolling layer, and ``"flowing"``, 1 where a
    cell flows, 0 where it is static; docs/model.md, sections 6.10.1-2) in the
    law's order.  The one definition of what a line holds: :func:`surface_line`
    writes it and :func:`surface_line_bytes` counts it.
    """
    from ..physics.flow import NEW_KEYS
    known = tuple(NEW_KEYS.values())
    states = tuple(states)
    bad = [s for s in states if s not in known]
    if bad or len(set(states)) != len(states):
        raise ParameterError(f"states = {quote(list(states))}: distinct names from "
                             f"{', '.join(known)}")
    return SURFACE_ARRAYS + tuple(s for s in known if s in states)


def surface_line_bytes(n, states=()):
    """Bytes of a surface line of ``n`` points before compression: its point arrays
    (:func:`surface_arrays`) and its points (3 coordinates), float64 each."""
    return (len(surface_arrays(states)) + 3) * 8 * int(n)


def surface_line(model, x):
    """The static surface of ``model`` as a line: ``(PolyData, "vtp")``.

    Points ``(x, model.h, 0)``; point arrays :func:`surface_arrays` of the
    model's flow law (``model.flow.cell_states``), read from the model's
    attributes of those names and written in float64 (``n`` values: nothing to
    save); field data ``time``.  A law without per-cell states writes the line
    as always, bit for bit.
    """
    import pyvista as pv
    x = np.asarray(x, dtype=float)
    pts = np.column_stack([x, model.h, np.zeros(x.size)])
    line = pv.lines_from_points(pts)
    for name in surface_arrays(model.flow.cell_states):
        line.point_data[name] = np.asarray(getattr(model, name), dtype=float)
    line.field_data["time"] = np.array([model.t])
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
    compressor, level : optional
        The compression of every file (:func:`serialize_dataset`; default
        zlib at VTK's level 5, as always).
    scale : float, optional
        The factor of every point's coordinates (:func:`scale_points`); default 1,
        the datasets as given.

    Attributes
    ----------
    frames : list of float
        The frame times of the series, in order.
    """

    def __init__(self, directory, frames=None, compressor="zlib", level=None, scale=1.0):
        self.directory = Path(directory)
        self.compressor, self.level = check_compression(compressor, level)
        self.scale = check_scale(scale)
        self.frames = _check_frames(frames)
        self._kinds = {}
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise WriteError(f"create {self.directory}: {describe_oserror(exc)}") from None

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
            data = scale_points(data, self.scale)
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
    import os
    from ..errors import ParameterError, check_flag, quote
    overwrite = check_flag("overwrite", overwrite)  # "no" replaced an earlier run
    if not isinstance(output, (str, os.PathLike)) or str(output) == "":
        raise ParameterError(f"output = {quote(output)}: must be a directory's path (a "
                             "str or a pathlib.Path, not empty)")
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
