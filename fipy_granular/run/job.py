"""The main job: run a configured model (any geometry) into an output directory.

The directory is the package's own (a marker file ``.fipy-granular`` is
written first, :mod:`fipy_granular.io.outdir`) and is locked while the job
writes into it.  In order, it receives:

1. ``config.toml`` (the fully resolved config that reproduces the run) and
   ``checkpoint.npz`` at t = 0;
2. the ParaView series (a frame at each of ``run.frames`` equal intervals),
   and checkpoints once ``run.checkpoint_seconds`` of wall time have passed
   since the last one, and on SIGINT/SIGTERM;
3. at the end ``metrics.json``, ``deposit.png`` and ``profiles.png`` (unless
   ``run.pictures`` is false), and only then a checkpoint marked complete.

So a job killed at any moment leaves a directory that ``--resume`` continues:
from the last checkpoint, taking exactly the steps and writing exactly the
frames of an uninterrupted run; a run whose results are missing gets them.
Every check happens before anything is written.  Time belongs to a
:class:`~fipy_granular.run.controller.Controller`; this module only wires the
handlers (frames, checkpoints, progress, signals) to it.
"""

import json
import os
import shutil
import signal
import sys
import stat
import tempfile
from pathlib import Path

from ..config.api import config_hash, estimate, resolve, to_toml
from ..config.flow import shear_blame
from ..config.physical import physical_metrics, physical_values
from ..config.units import record_of
from ..errors import (ConfigError, OutputError, ParameterError, SimulationError, WriteError,
                      quote)
from ..geometries import geometry_of
from ..io.atomic import atomic_write_text, file_mode
from ..io.names import describe_oserror
from ..io.checkpoint import save_checkpoint
from ..io.ledger import claim
from ..io.outdir import OutputDirectory, directory_state, state_or_refusal
from .controller import Controller
from .progress import Progress
from .resume import checkpoint_meta, resume_state

__all__ = ["run_job", "run_resolved", "redraw", "Interrupted"]


class Interrupted(Exception):
    """The run was stopped by a signal after writing a checkpoint."""


def _check_disk(cfg, out):
    """Refuse a run whose frames and checkpoints cannot fit on the disk (before writing)."""
    need = estimate(cfg)["disk_bytes"]
    probe = out if out.exists() else next((p for p in out.resolve().parents if p.exists()), None)
    if probe is None:
        return
    free = shutil.disk_usage(probe).free
    if need > free:
        raise ConfigError(f"run.frames = {cfg['run']['frames']!r}: the output may need "
                          f"{need / 1e9:.3g} GB (uncompressed), {probe} has "
                          f"{free / 1e9:.3g} GB free; lower "
                          "run.frames, set run.vtk = false, choose another --output, or give "
                          "--force to try (compressed frames take less; a full disk later "
                          "stops the run with its last good checkpoint)")


#: the nominal cost of a step per surface cell (s): the compiled loops measure 30-70 ns
NOMINAL_COST = 50e-9
#: wall seconds of stepping beyond which a run is refused unless forced (a week)
MAX_SECONDS = 7 * 24 * 3600.0


def _check_time(cfg):
    """Refuse a run whose stepping would take more than :data:`MAX_SECONDS` (a week) at the
    nominal cost, before anything is built (one line naming the key that sets its length)."""
    geo = geometry_of(cfg)
    steps, cells = geo.estimate(cfg)["steps"], geo.surface_cells(cfg)
    seconds = steps * cells * NOMINAL_COST
    if seconds <= MAX_SECONDS:
        return
    r = cfg["run"]
    leads, clause = shear_blame(cfg, steps, MAX_SECONDS / (cells * NOMINAL_COST),
                                lambda alt: geo.estimate(alt)["steps"])
    key = next((k for k in ("duration", "rise", "rotations", "fraction")
                if r.get(k) is not None), "duration")
    key, value = ("flow.shear_rate", cfg["flow"]["shear_rate"]) if leads else \
        (f"run.{key}", r.get(key))
    raise ConfigError(f"{key} = {value!r}: the run would take about {steps:.3g} steps "
                      f"of {cells:,} cells, some {seconds:.3g} s ({seconds / 86400:.3g} days) "
                      f"of stepping at {NOMINAL_COST * 1e9:.0f} ns per cell and step, more "
                      "than a week; shorten it or coarsen the grid (`--dry-run` measures the "
                      f"cost here), or give --force to run it anyway{clause}")


def run_job(cfg=None, output="silo-output", overwrite=False, resume=False, quiet=False,
            stream=None, force=False):
    """Run a configured model (any geometry); returns the metrics (also in ``metrics.json``).

    Parameters
    ----------
    cfg : dict, optional
        A config (raw or resolved); default the built-in one.  With
        ``resume`` it may be left out (the directory's config is used).
    output : path
        The output directory: created, or the package's own (see
        :class:`~fipy_granular.io.outdir.OutputDirectory`).
    overwrite, resume : bool
        Replace the files of an earlier run there, or continue it.
    quiet : bool
        No progress output.
    force : bool
        Run it even if its stepping would take more than a week (:data:`MAX_SECONDS` at
        the nominal cost) or its output's upper bound exceeds the free disk; without it
        such a run is refused before anything is built.

    Raises
    ------
    ConfigError, CheckpointError, OutputError
        Bad input, found before anything is written.
    ParameterError
        ``overwrite`` and ``resume`` both given (contradictory).
    Interrupted
        SIGINT or SIGTERM: a checkpoint was written, ``resume`` continues.
    SimulationError, WriteError
        The run broke, or a write failed; the last good files are kept.
    """
    if overwrite and resume:
        raise ParameterError("overwrite = True and resume = True: contradictory (overwrite "
                             "replaces an earlier run, resume continues it); give one of them")
    if cfg is not None or not resume:
        cfg = resolve(cfg)
    return run_resolved(cfg, output, overwrite, resume, quiet, stream, force)


def run_resolved(cfg, output="silo-output", overwrite=False, resume=False, quiet=False,
                 stream=None, force=False):
    """:func:`run_job` of a config :func:`~fipy_granular.config.api.resolve` has resolved
    (or None with ``resume``), without resolving it again."""
    out = Path(output)
    state_or_refusal(out)  # a name the file system refuses (too long): one line, first
    given = cfg
    if not resume:
        geometry_of(cfg).check_output(cfg, out)
        if not force:
            _check_time(cfg)
        model, plan = geometry_of(cfg).build(cfg)  # every check happens here, before any write
        if not force:
            _check_disk(cfg, out)
    mode = "resume" if resume else ("overwrite" if overwrite else "new")
    with OutputDirectory(out, mode, kind="run"):
        if resume:
            cfg, state, meta = resume_state(given, out)
            geometry_of(cfg).check_output(cfg, out)
            if meta.get("complete") and (out / "metrics.json").is_file():
                raise ConfigError(f"resume = {str(out)!r}: that run is complete")
            model, plan = geometry_of(cfg).build(cfg)
        if resume and state is None:  # stopped before its first checkpoint: from t = 0
            resume = False
        if resume:
            model.restore(state)  # checked against the model's spec and books
            model.wall_time = float(meta.get("wall_time", 0.0))
            frames = [float(t) for t in meta.get("frames", [])]
            frame_values = [tuple(m) for m in meta.get("frame_means", [])]
            elapsed0 = float(meta.get("elapsed", 0.0))
            h_start = float(meta.get("h_start", 0.0))
            for name, write in geometry_of(cfg).start_outputs(cfg):
                if not (out / name).is_file():
                    write(out / name)
        else:
            atomic_write_text(out / "config.toml", to_toml(cfg))
            for name, write in geometry_of(cfg).start_outputs(cfg):
                write(out / name)
            frames, frame_values, elapsed0 = [], [], 0.0
            h_start = geometry_of(cfg).start_value(model)
            save_checkpoint(out / "checkpoint.npz", model.state(),
                            checkpoint_meta(cfg, model, False, frames, frame_values, 0.0, h_start))
        return _run(cfg, model, plan, out, frames, frame_values, elapsed0, h_start, quiet, stream)


def _run(cfg, model, plan, out, frames, frame_values, elapsed0, h_start, quiet, stream):
    kind = geometry_of(cfg)
    times = kind.frame_times(cfg, plan["until"])
    ctl = Controller(model, times, frames_done=len(frames))
    wall = model.wall_time
    model.advance(model.t, max_steps=0)  # compile (or load) the kernels before timing
    model.wall_time = wall  # the time of stepping only
    if not quiet:
        for note in kind.notes(cfg):
            print(f"[fipy-granular] note: {note}", file=stream or sys.stderr, flush=True)
    progress = Progress(plan["until"], plan["gamma"],
                         lambda s: kind.progress_text(s, h_start), model.t, quiet=quiet,
                         stream=stream)

    saved = [None]

    def checkpoint(s, complete=False):
        # a stop that lands during (or just after) a periodic checkpoint finds the state it
        # holds: not written twice (at the lab size a checkpoint is 90-175 MB)
        key = (s.t, s.steps, len(frames), complete)
        if key == saved[0]:
            return
        save_checkpoint(out / "checkpoint.npz", s.state(),
                        checkpoint_meta(cfg, s, complete, frames, frame_values,
                              elapsed0 + progress.elapsed, h_start))
        saved[0] = key

    if cfg["run"]["vtk"]:
        for write in kind.frame_writers(out, frames, cfg, ctl.check_stop):
            ctl.add_frame_handler(lambda s, k, write=write: write(s))

    def record(s, k):
        frames.append(s.t)
        if k > 0:
            frame_values.append((s.t, kind.frame_value(s)))
    ctl.add_frame_handler(record)
    ctl.add_wall_handler(progress, 0.0)
    ctl.add_wall_handler(checkpoint, cfg["run"]["checkpoint_seconds"])

    old = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            old[sig] = signal.signal(sig, lambda signum, _frame: ctl.request_stop(signum))
        except ValueError:  # not the main thread: no signal handling
            pass

    def stop_here():
        """A signal in the results phase: stop at this boundary (the checkpoint of the final
        state is written, not complete: ``--resume`` finishes the results)."""
        if ctl.stop_reason is not None:
            raise Interrupted(ctl.stop_reason)

    try:
        try:
            status = ctl.run()
            checkpoint(model)  # the final state (or the one at the stop), not yet complete
            if status == "stopped":
                raise Interrupted(ctl.stop_reason)
        except SimulationError as exc:
            raise SimulationError(f"{exc}; the last good checkpoint is in "
                                  f"{out / 'checkpoint.npz'}") from None
        finally:
            progress.close()
        # results first, then the mark of completion; the signals still stop it, between files
        result = kind.metrics(model, frame_values, config_hash(cfg))
        notes = kind.result_notes(cfg, model, result, h_start)
        if notes:  # a result short of what was asked: said, not passed as a plain success
            result["notes"] = notes
            result.setdefault("units", {})["notes"] = ("one-line notes on a result that falls "
                                                       "short of what the config asked")
        result["elapsed_s"] = elapsed0 + progress.elapsed
        result.setdefault("units", {})["elapsed_s"] = ("s: wall time of the job up to metrics.json "
                                                       "(the closing line's adds the pictures)")
        if "units" in cfg:  # the config used physical units: the same numbers in lab units too
            record = record_of(cfg)
            result["physical"] = physical_metrics(record, result, kind.metric_kinds)
            result["config_physical"] = physical_values(record, cfg)
        stop_here()
        atomic_write_text(out / "metrics.json", json.dumps(result, indent=2, default=float) + "\n")
        outputs = ((kind.final_outputs(model) if cfg["run"]["vtk"] else [])
                   + (kind.pictures(model, frame_values, cfg) if cfg["run"]["pictures"] else []))
        for k, output in enumerate(outputs, start=1):
            stop_here()
            if not quiet:  # progress through the final files, not silence after 100%
                print(f"[fipy-granular] writing {output[0]} ({k}/{len(outputs)})",
                      file=sys.stderr if stream is None else stream, flush=True)
            _draw(model, out, [output])
        stop_here()
        checkpoint(model, complete=True)
        result["elapsed_s"] = elapsed0 + progress.elapsed  # the job's, the final files included
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    return result


def _draw(model, out, outputs):
    """Each picture drawn into a new temporary file (its suffix kept) and renamed when whole.

    The temporary file is created with ``mkstemp`` (a new name that did not
    exist: nothing planted under a predictable name can be written through),
    and it must still be a regular file when it is renamed.
    """
    for name, draw in outputs:
        claim(out / name)  # only a picture of the package's is replaced
        tmp = None
        try:
            fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{name}.",
                                       suffix=f".tmp{Path(name).suffix}")
            try:  # the mode of any other file of the run (mkstemp makes it 0600)
                os.fchmod(fd, file_mode(out / name))
            finally:
                os.close(fd)
            tmp = Path(tmp)
            draw(model, tmp)
            if not stat.S_ISREG(os.lstat(tmp).st_mode):
                raise WriteError(f"{name}: its temporary file {tmp.name} was replaced by "
                                 "something else while it was drawn; nothing was written")
            os.replace(tmp, out / name)
            tmp = None
        except WriteError:
            raise
        except OSError as exc:
            raise WriteError(f"write {out / name}: {describe_oserror(exc)}; the run is in "
                             f"{out / 'checkpoint.npz'}: `--resume` retries") from None
        except Exception as exc:  # noqa: BLE001 - a picture must not lose the run
            raise WriteError(f"{name}: drawing failed ({type(exc).__name__}: "
                             f"{str(exc).splitlines()[0][:80] if str(exc) else ''}); the run is "
                             f"in {out / 'checkpoint.npz'}: `--resume` retries, or set "
                             "run.pictures = false") from None
        finally:
            if tmp is not None:
                try:
                    if not stat.S_ISDIR(os.lstat(tmp).st_mode):
                        os.unlink(tmp)
                except OSError:
                    pass


def redraw(directory, quiet=True, stream=None):
    """Draw the pictures of a finished run again (``fipy-granular redraw RUN``); their names.

    The directory must be the package's own and hold a run marked complete; its
    model is rebuilt from ``config.toml`` and the checkpoint (checked as by a
    resume), and each picture is drawn as at the end of the run, replacing the
    old one (a picture of the package's only).
    """
    out = Path(directory)
    why = {"missing": "does not exist", "file": "is a file, not a run's directory",
           "empty": "is empty: no run to redraw",
           "foreign": "not a fipy-granular output directory"}.get(directory_state(out))
    if why is not None:  # said as redraw's (the resume's words name --overwrite, --output)
        raise OutputError(f"redraw = {quote(str(out))}: {why}")
    try:
        directory = OutputDirectory(out, "resume", kind="run")
        directory.__enter__()
    except OutputError as exc:  # in use by a live run, or another kind's (a sweep)
        raise OutputError(str(exc).replace(" or choose another --output", "")
                          .replace("; choose another --output", "")) from None
    try:
        cfg, state, meta = resume_state(None, out)
        if meta.get("complete") is not True:
            raise ConfigError(f"redraw = {str(out)!r}: that run has not finished; finish it "
                              f"with `fipy-granular run --resume {out}`")
        kind = geometry_of(cfg)
        model, _ = kind.build(cfg)
        model.restore(state)
        model.wall_time = float(meta.get("wall_time", 0.0))
        frame_values = [tuple(m) for m in meta.get("frame_means", [])]
        outputs = kind.pictures(model, frame_values, cfg)
        for k, output in enumerate(outputs, start=1):
            if not quiet:
                print(f"[fipy-granular] drawing {output[0]} ({k}/{len(outputs)})",
                      file=sys.stderr if stream is None else stream, flush=True)
            _draw(model, out, [output])
    finally:
        directory.__exit__(None, None, None)
    return [name for name, _ in outputs]
