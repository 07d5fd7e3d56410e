"""The main job: run a configured silo fill into an output directory.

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
:class:`~fipy_granular.controller.Controller`; this module only wires the
handlers (frames, checkpoints, progress, signals) to it.
"""

import json
import math
import shutil
import signal
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__
from .config import config_hash, estimate, load, resolve, to_toml
from .controller import Controller, frame_times
from .errors import CheckpointError, ConfigError, SimulationError, WriteError
from .io.checkpoint import load_checkpoint, save_checkpoint
from .io.atomic import atomic_write_text, describe_oserror, file_mode
from .io.outdir import OutputDirectory
from .kinds import kind_of

__all__ = ["run_job", "dry_run", "Interrupted", "metrics", "summarise", "CHECKPOINT_FORMAT"]

#: seconds between progress log lines when not on a terminal
_LOG_SECONDS = 30.0
#: wall seconds of stepping before the first estimate of the time left
_ETA_AFTER = 0.5

#: version of the checkpoint layout (2: frames and frame_means owned by the controller)
CHECKPOINT_FORMAT = 2


class Interrupted(Exception):
    """The run was stopped by a signal after writing a checkpoint."""


class _Progress:
    """A tqdm bar on a terminal, a log line every 30 s otherwise, nothing when quiet.

    The time left is the simulated time left over the simulation's pace
    since this progress started (simulated time per wall second, frames and
    checkpoints included), so it holds from the first update on, and for a
    resumed run as well.
    """

    def __init__(self, until, gamma, describe, t_start, quiet=False, stream=None):
        self.until, self.gamma, self.describe = until, gamma, describe
        self.stream = sys.stderr if stream is None else stream
        self.quiet = quiet
        self.bar = None
        self.start = time.monotonic()
        self.t_start = t_start
        self.last_log = self.start
        self.finished = False
        if not quiet and self.stream.isatty():
            try:
                from tqdm import tqdm
                # a tty that reports no size (0 x 0) would hide the bar: fall back
                size = shutil.get_terminal_size((100, 24))
                self.bar = tqdm(total=round(until * gamma, 6), initial=round(t_start * gamma, 6),
                                unit="t", file=self.stream,
                                ncols=size.columns if size.columns > 0 else 100,
                                nrows=size.lines if size.lines > 1 else 24,
                                bar_format="{l_bar}{bar}| t {n:.0f}/{total:.0f} {postfix}")
            except ImportError:  # progress bars are optional
                self.bar = None

    @property
    def elapsed(self):
        """Wall seconds since the job started stepping."""
        return time.monotonic() - self.start

    def eta(self, t):
        """Seconds left at simulated time ``t`` (NaN before any progress)."""
        elapsed = self.elapsed
        if t <= self.t_start or elapsed < _ETA_AFTER:
            return math.nan
        return (self.until - t) * elapsed / (t - self.t_start)

    def __call__(self, silo):
        if self.quiet:
            return
        text = self.describe(silo)
        done = silo.t / self.until if self.until > 0 else 1.0
        eta = self.eta(silo.t)
        eta_text = "?" if not math.isfinite(eta) else f"{eta:.0f} s"
        if self.bar is not None:
            self.bar.n = round(silo.t * self.gamma, 6)
            self.bar.set_postfix_str(f"{text}, {silo.steps} steps, "
                                     f"{self.elapsed:.0f} s elapsed, ~{eta_text} left",
                                     refresh=False)
            self.bar.refresh()
            return
        now = time.monotonic()
        if done >= 1.0 and self.finished:
            return  # the closing line once
        if now - self.last_log >= _LOG_SECONDS or done >= 1.0:
            self.finished = done >= 1.0
            print(f"[fipy-granular] t = {silo.t * self.gamma:.1f}/{self.until * self.gamma:.1f} "
                  f"({100 * done:.0f}%), {text}, {silo.steps} steps, "
                  f"{self.elapsed:.0f} s elapsed, ~{eta_text} left", file=self.stream,
                  flush=True)
            self.last_log = now

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _meta(cfg, silo, complete, frames, frame_means, elapsed, h_start):
    return dict(version=__version__, format=CHECKPOINT_FORMAT, config_hash=config_hash(cfg),
                t=silo.t, steps=silo.steps, complete=complete, frames=list(frames),
                frame_means=[list(m) for m in frame_means], wall_time=silo.wall_time,
                elapsed=elapsed, h_start=h_start)


def _checkpoint_bytes(spec):
    """The largest checkpoint this run can write: its arrays, the meta (UTF-32) and zip overhead."""
    from .io.checkpoint import META_MAX_CHARS
    data = sum(8 * max(int(np.prod(shape)), 1) for shape, *_ in spec.values())
    return int(1.1 * data) + 4 * META_MAX_CHARS + 2**16


def _check_meta(meta, times, where):
    """The untrusted meta of a checkpoint: types, frames on this run's frame times."""
    def bad(what):
        return CheckpointError(f"resume = {where!r}: checkpoint {what}")
    if not isinstance(meta, dict):
        raise bad("meta is not a table")
    if meta.get("format") != CHECKPOINT_FORMAT or not isinstance(meta.get("version"), str) \
            or meta["version"].split(".")[:2] != __version__.split(".")[:2]:
        raise CheckpointError(f"resume = {where!r}: checkpoint written by fipy_granular "
                              f"{str(meta.get('version'))[:20]} (format "
                              f"{str(meta.get('format'))[:20]}), this is {__version__} (format "
                              f"{CHECKPOINT_FORMAT}): not compatible")
    frames = meta.get("frames", [])
    if not isinstance(frames, list) or len(frames) > len(times):
        raise bad("frames: not a list of this run's frame times")
    for t, want in zip(frames, times):
        if isinstance(t, bool) or not isinstance(t, (int, float)) or \
                not math.isclose(t, want, rel_tol=1e-12, abs_tol=1e-300):
            raise bad("frames: not this run's frame times")
    means = meta.get("frame_means", [])
    if not isinstance(means, list) or len(means) > len(frames) or not all(
            isinstance(m, list) and len(m) == 2 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in m) for m in means):
        raise bad("frame_means: not pairs of finite numbers, one per frame")
    h = meta.get("h_start", 0.0)
    if isinstance(h, bool) or not isinstance(h, (int, float)) or not math.isfinite(h):
        raise bad("h_start: not a finite height")
    for key in ("wall_time", "elapsed"):
        v = meta.get(key, 0.0)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v < 1e12:
            raise bad(f"{key}: not a number of seconds")
    if not isinstance(meta.get("complete", False), bool):
        raise bad("complete: not true or false")


def _resume_state(cfg, out):
    """The config, checkpoint state and meta of an existing run directory, all checked."""
    cfg_path, ckpt = out / "config.toml", out / "checkpoint.npz"
    for path in (cfg_path, ckpt):
        if not path.is_file():
            raise ConfigError(f"resume = {str(out)!r}: {path.name} is missing there (or not a "
                              "regular file); nothing to resume")
    stored = load(cfg_path)
    if cfg is not None and config_hash(cfg) != config_hash(stored):
        raise CheckpointError(f"resume = {str(out)!r}: the checkpoint was made by a different "
                              "config (compare with its config.toml); run without --resume or "
                              "with that config")
    kind = kind_of(stored)
    spec = kind.state_spec(stored)
    state, meta = load_checkpoint(ckpt, spec=spec, max_bytes=_checkpoint_bytes(spec))
    times = frame_times(kind.until(stored), frames=stored["run"]["frames"])
    _check_meta(meta, times, str(out))
    if meta.get("config_hash") != config_hash(stored):
        raise CheckpointError(f"resume = {str(out)!r}: checkpoint and config.toml do not belong "
                              "together")
    if not 0 <= state["t"] <= times[-1]:
        raise CheckpointError(f"resume = {str(out)!r}: checkpoint time {state['t']!r} outside "
                              f"the run [0, {times[-1]:g}]")
    return stored, state, meta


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
                          "run.frames, set run.vtk = false or choose another --output")


def run_job(cfg=None, output="silo-output", overwrite=False, resume=False, quiet=False,
            stream=None):
    """Run a silo fill; returns the metrics (also written to ``metrics.json``).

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

    Raises
    ------
    ConfigError, CheckpointError, OutputError
        Bad input, found before anything is written.
    Interrupted
        SIGINT or SIGTERM: a checkpoint was written, ``resume`` continues.
    SimulationError, WriteError
        The run broke, or a write failed; the last good files are kept.
    """
    out = Path(output)
    given = None if cfg is None else resolve(cfg)
    if not resume:
        cfg = resolve(given)
        silo, plan = kind_of(cfg).build(cfg)  # every check happens here, before any write
        _check_disk(cfg, out)
    mode = "resume" if resume else ("overwrite" if overwrite else "new")
    with OutputDirectory(out, mode, kind="run"):
        if resume:
            cfg, state, meta = _resume_state(given, out)
            if meta.get("complete") and (out / "metrics.json").is_file():
                raise ConfigError(f"resume = {str(out)!r}: that run is complete")
            silo, plan = kind_of(cfg).build(cfg)
            silo.restore(state)  # checked against the silo's spec and books
            silo.wall_time = float(meta.get("wall_time", 0.0))
            frames = [float(t) for t in meta.get("frames", [])]
            frame_means = [tuple(m) for m in meta.get("frame_means", [])]
            elapsed0 = float(meta.get("elapsed", 0.0))
            h_start = float(meta.get("h_start", 0.0))
        else:
            atomic_write_text(out / "config.toml", to_toml(cfg))
            frames, frame_means, elapsed0 = [], [], 0.0
            h_start = kind_of(cfg).start_value(silo)
            save_checkpoint(out / "checkpoint.npz", silo.state(),
                            _meta(cfg, silo, False, frames, frame_means, 0.0, h_start))
        return _run(cfg, silo, plan, out, frames, frame_means, elapsed0, h_start, quiet, stream)


def _run(cfg, silo, plan, out, frames, frame_means, elapsed0, h_start, quiet, stream):
    kind = kind_of(cfg)
    times = frame_times(plan["until"], frames=cfg["run"]["frames"])
    ctl = Controller(silo, times, frames_done=len(frames))
    wall = silo.wall_time
    silo.advance(silo.t, max_steps=0)  # compile (or load) the kernels before timing
    silo.wall_time = wall  # the time of stepping only
    progress = _Progress(plan["until"], plan["gamma"],
                         lambda s: kind.progress_text(s, h_start), silo.t, quiet=quiet,
                         stream=stream)

    def checkpoint(s, complete=False):
        save_checkpoint(out / "checkpoint.npz", s.state(),
                        _meta(cfg, s, complete, frames, frame_means,
                              elapsed0 + progress.elapsed, h_start))

    if cfg["run"]["vtk"]:
        for write in kind.frame_writers(out, frames, cfg):
            ctl.add_frame_handler(lambda s, k, write=write: write(s))

    def record(s, k):
        frames.append(s.t)
        if k > 0:
            frame_means.append((s.t, kind.frame_value(s)))
    ctl.add_frame_handler(record)
    ctl.add_wall_handler(progress, 0.0)
    ctl.add_wall_handler(checkpoint, cfg["run"]["checkpoint_seconds"])

    old = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            old[sig] = signal.signal(sig, lambda signum, _frame: ctl.request_stop(signum))
        except ValueError:  # not the main thread: no signal handling
            pass
    try:
        status = ctl.run()
        checkpoint(silo)  # the final state (or the one at the stop), not yet complete
        if status == "stopped":
            raise Interrupted(ctl.stop_reason)
    except SimulationError as exc:
        raise SimulationError(f"{exc}; the last good checkpoint is in {out / 'checkpoint.npz'}") \
            from None
    finally:
        progress.close()
        for sig, handler in old.items():
            signal.signal(sig, handler)

    # results first, then the mark of completion
    result = kind.metrics(silo, frame_means, config_hash(cfg))
    result["elapsed_s"] = elapsed0 + progress.elapsed
    result.setdefault("units", {})["elapsed_s"] = "s: wall time of the job, writing included"
    if "units" in cfg:  # the config used physical units: the same numbers in lab units too
        from . import units
        record = units.record_of(cfg)
        result["physical"] = units.physical_metrics(record, result, kind.metric_kinds)
        result["config_physical"] = units.physical_values(record, cfg)
    atomic_write_text(out / "metrics.json", json.dumps(result, indent=2, default=float) + "\n")
    if cfg["run"]["vtk"]:
        _draw(silo, out, kind.final_outputs(silo))
    if cfg["run"]["pictures"]:
        _draw(silo, out, kind.pictures(silo, frame_means, cfg))
    checkpoint(silo, complete=True)
    return result


def _draw(silo, out, outputs):
    """Each picture drawn into a new temporary file (its suffix kept) and renamed when whole.

    The temporary file is created with ``mkstemp`` (a new name that did not
    exist: nothing planted under a predictable name can be written through),
    and it must still be a regular file when it is renamed.
    """
    import os
    import stat
    import tempfile
    from .io.ledger import claim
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
            draw(silo, tmp)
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


def metrics(model, cfg, frame_values=()):
    """Numbers that describe a finished run, each with its unit (see ``units``)."""
    return kind_of(cfg).metrics(model, frame_values, config_hash(cfg))


def dry_run(cfg=None, measure=True):
    """What a run would cost, without running it: lines for ``fipy-granular run --dry-run``.

    Cells, steps (an estimate from the step limits), memory, disk per frame
    and in all, and the expected time from a cost per cell and step measured
    here on a short piece of the same fill (at most 2000 cells wide).
    """
    cfg = resolve(cfg)
    est = estimate(cfg)
    r = cfg["run"]
    if "silo" in cfg:
        s = cfg["silo"]
        cells = s["nx"]
        head = (f"cells: {s['nx']} along the slope, deposit {s['nx']} x {s['ny']} = "
                f"{s['nx'] * s['ny']:,}")
    else:
        cells = est["nr"] if "nr" in est else est["n"]  # rings / surface cells
        head = f"cells: {cells} along the surface, {est['cells']:,} in the bed or deposit"
    lines = [head,
             f"steps: about {est['steps']:,.0f} (duration "
             f"{kind_of(cfg).until(cfg) * cfg['mixture']['gamma']:.6g} / gamma)",
             f"memory: about {est['memory_bytes'] / 1e6:,.1f} MB",
             f"disk: at most {est['frame_bytes'] / 1e6:,.2f} MB per frame x {r['frames'] + 1} "
             f"frames{'' if r['vtk'] else ' (run.vtk = false: none written)'}, checkpoint "
             f"{est['checkpoint_bytes'] / 1e6:,.2f} MB; at most "
             f"{est['disk_bytes'] / 1e6:,.1f} MB in all (uncompressed; the frames are "
             "compressed, often several times smaller)"]
    if measure:
        cost = measure_cost(cfg)
        total = cost * cells * est["steps"]
        lines.append(f"expected time: about {total:,.1f} s of stepping, frames and pictures "
                     f"aside ({cost * 1e9:.0f} ns per cell and "
                     "step, measured now)")
    return lines


def measure_cost(cfg, seconds=0.3):
    """Wall seconds per surface cell and step of this config's run, measured on a short run.

    A silo is measured on a piece at most 2000 cells wide (the cost per cell
    and step is flat in nx); other kinds on the model itself.
    """
    import copy
    small = copy.deepcopy(cfg)
    if "silo" in cfg and kind_of(cfg).name == "silo":
        nx = min(cfg["silo"]["nx"], 2000)
        small["silo"].update(nx=nx, length=cfg["silo"]["length"] * nx / cfg["silo"]["nx"],
                             height=None, ny=None)
        small = resolve(small)
    model, plan = kind_of(cfg).build(small)
    model.advance(model.t, max_steps=0)  # compile (or load) the kernels before timing
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds and model.t < plan["until"]:
        steps += model.advance(plan["until"], max_steps=200)
    return (time.perf_counter() - start) / max(steps, 1) / model.cells


def summarise(directory):
    """Lines describing an output directory (for ``fipy-granular info``), units with numbers."""
    out = Path(directory)
    if not (out / "config.toml").is_file():
        raise ConfigError(f"directory = {str(out)!r}: not a fipy-granular output directory "
                          "(no config.toml)")
    cfg = load(out / "config.toml")
    kind = kind_of(cfg)
    g = cfg["mixture"]["gamma"]
    lines = [f"run in {out}",
             f"  mixture: preset {cfg['mixture']['preset']!r}, lambda = "
             f"{cfg['mixture']['lam']:g}"] + kind.summary_lines(cfg)
    if (out / "checkpoint.npz").is_file():
        spec = kind.state_spec(cfg)
        try:
            state, meta = load_checkpoint(out / "checkpoint.npz", spec=spec,
                                          max_bytes=_checkpoint_bytes(spec))
        except CheckpointError as exc:
            lines.append(f"  checkpoint: unusable ({exc})")
        else:
            status = "complete" if meta.get("complete") is True else "interrupted or running"
            lines.append(f"  state: {status} at t = {state['t'] * g:.1f} / gamma, "
                         f"{state['steps']} steps, {len(meta.get('frames', []))} frames")
            if meta.get("complete") is not True:
                lines.append(f"  resume with: fipy-granular run --resume {out}")
    if (out / "metrics.json").is_file():
        try:
            m = json.loads((out / "metrics.json").read_text()[:2**20])
            lines += kind.metric_lines(m)
            lines.append(f"  {m['steps']} steps; {_fmt(m['wall_time_s'])} s computing"
                         + (f", {_fmt(m['elapsed_s'])} s in all" if m.get("elapsed_s")
                            is not None else ""))
        except (ValueError, KeyError, TypeError) as exc:
            lines.append(f"  metrics.json: unreadable ({type(exc).__name__})")
    if "units" in cfg:
        from . import units
        record = units.record_of(cfg)
        lines.append("  in physical units: " + ", ".join(
            f"{k} = {v['value']:.4g} {v['unit']}"
            for k, v in units.physical_values(record, cfg).items()))
        if (out / "metrics.json").is_file():
            try:
                phys = json.loads((out / "metrics.json").read_text()[:2**20]).get("physical", {})
                keep = [k for k in phys if k.startswith(("layers.wavelength", "segregation_front",
                                                         "rise_rate", "t"))]
                lines.append("  results in physical units: " + ", ".join(
                    f"{k} = {phys[k]['value']:.4g} {phys[k]['unit']}" for k in keep
                    if isinstance(phys[k], dict) and phys[k].get("value") is not None))
            except (ValueError, KeyError, TypeError):
                pass
    return lines


def _fmt(value, digits=3):
    return "none" if value is None else f"{value:.{digits}g}"
