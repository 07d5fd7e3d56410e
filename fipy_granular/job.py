"""The main job: run a configured silo fill into an output directory.

The directory receives ``config.toml`` (the fully resolved config that
reproduces the run), the ParaView series, ``checkpoint.npz`` (rewritten
atomically at a frame once ``run.checkpoint_seconds`` of wall time have
passed since the last one, and on SIGINT/SIGTERM), and at the end
``metrics.json``, ``deposit.png`` and ``profiles.png`` (unless ``run.pictures``
is false).  Everything is
checked before anything is written.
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
from .analysis import layers, segregation_front
from .config import ConfigError, build, config_hash, load, resolve, to_toml
from .io.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from .io.vtk import atomic_write_text
from .silo import SimulationError

__all__ = ["run_job", "Interrupted", "metrics", "summarise", "CHECKPOINT_FORMAT"]

CHECKPOINT_FORMAT = 1


class Interrupted(Exception):
    """The run was stopped by a signal after writing a checkpoint."""


class _Progress:
    """A tqdm bar on a terminal, periodic log lines otherwise, nothing when quiet."""

    def __init__(self, until, gamma, d, quiet=False, stream=None):
        self.until, self.gamma, self.d = until, gamma, d
        self.stream = sys.stderr if stream is None else stream
        self.quiet = quiet
        self.bar = None
        self.start = time.monotonic()
        self.last_log = -math.inf
        self.h0 = None
        if not quiet and self.stream.isatty():
            try:
                from tqdm import tqdm
                # a tty that reports no size (0 x 0) would hide the bar: fall back
                size = shutil.get_terminal_size((100, 24))
                self.bar = tqdm(total=round(until * gamma, 6), unit="t", file=self.stream,
                                ncols=size.columns if size.columns > 0 else 100,
                                nrows=size.lines if size.lines > 1 else 24,
                                bar_format="{l_bar}{bar}| t {n:.0f}/{total:.0f} "
                                           "[{elapsed}<{remaining}] {postfix}")
            except ImportError:  # progress bars are optional
                self.bar = None

    def __call__(self, silo):
        if self.quiet:
            return
        if self.h0 is None:
            self.h0 = float(np.mean(silo.h))
        rise = (float(np.mean(silo.h)) - self.h0) / self.d
        done = silo.t / self.until if self.until > 0 else 1.0
        if self.bar is not None:
            self.bar.n = round(silo.t * self.gamma, 6)
            self.bar.set_postfix_str(f"mean rise {rise:.1f} d, {silo.steps} steps", refresh=False)
            self.bar.refresh()
            return
        now = time.monotonic()
        if now - self.last_log >= 30.0 or done >= 1.0:
            elapsed = now - self.start
            eta = elapsed * (1 - done) / done if done > 0 else math.nan
            print(f"[fipy-granular] t = {silo.t * self.gamma:.1f}/{self.until * self.gamma:.1f} "
                  f"({100 * done:.0f}%), mean rise {rise:.1f} d, {silo.steps} steps, "
                  f"{elapsed:.0f} s elapsed, ~{eta:.0f} s left", file=self.stream, flush=True)
            self.last_log = now

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _meta(cfg, silo, complete, frames):
    return dict(version=__version__, format=CHECKPOINT_FORMAT, config_hash=config_hash(cfg),
                t=silo.t, steps=silo.steps, complete=complete, frames=frames,
                wall_time=silo.wall_time)


def _prepare_directory(output, overwrite, resume):
    out = Path(output)
    if resume:
        return out
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        if not overwrite:
            raise ConfigError(f"output = {str(out)!r}: exists and is not empty; give "
                              "--overwrite to replace it or --resume to continue it")
    return out


def _resume_state(cfg, out):
    """The config and checkpoint of an existing run directory (checked)."""
    cfg_path, ckpt = out / "config.toml", out / "checkpoint.npz"
    if not cfg_path.exists() or not ckpt.exists():
        raise ConfigError(f"resume = {str(out)!r}: no config.toml and checkpoint.npz there")
    stored = load(cfg_path)
    if cfg is not None and config_hash(cfg) != config_hash(stored):
        raise CheckpointError(f"resume = {str(out)!r}: the checkpoint was made by a different "
                              "config (compare with its config.toml); run without --resume or "
                              "with that config")
    state, meta = load_checkpoint(ckpt)
    if meta.get("format") != CHECKPOINT_FORMAT or str(meta.get("version", "")).split(".")[:2] \
            != __version__.split(".")[:2]:
        raise CheckpointError(f"resume = {str(out)!r}: checkpoint written by fipy_granular "
                              f"{meta.get('version')} (format {meta.get('format')}), this is "
                              f"{__version__} (format {CHECKPOINT_FORMAT}): not compatible")
    if meta.get("config_hash") != config_hash(stored):
        raise CheckpointError(f"resume = {str(out)!r}: checkpoint and config.toml do not belong "
                              "together")
    return stored, state, meta


def run_job(cfg=None, output="silo-output", overwrite=False, resume=False, quiet=False,
            stream=None):
    """Run a silo fill; returns the metrics (also written to ``metrics.json``).

    Parameters
    ----------
    cfg : dict, optional
        A config (raw or resolved); default the built-in one.  With
        ``resume`` it may be left out (the directory's config is used).
    output : path
        The output directory.
    overwrite, resume : bool
        Replace an existing directory, or continue the run it holds.
    """
    out = _prepare_directory(output, overwrite, resume)
    if resume:
        cfg = None if cfg is None else resolve(cfg)
        cfg, state, meta = _resume_state(cfg, out)
        if meta.get("complete"):
            raise ConfigError(f"resume = {str(out)!r}: that run is complete")
    else:
        cfg = resolve(cfg)
    silo, plan = build(cfg)  # every check happens here, before any file is written
    frames = []
    if resume:
        silo.restore(state)
        silo.wall_time = float(meta.get("wall_time", 0.0))
        frames = list(meta.get("frames", []))
    else:
        if out.exists() and overwrite:
            shutil.rmtree(out)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "config.toml", to_toml(cfg))
        save_checkpoint(out / "checkpoint.npz", silo.state(), _meta(cfg, silo, False, frames))

    d, gamma = plan["grain_size"], plan["gamma"]
    progress = _Progress(plan["until"], gamma, d, quiet=quiet, stream=stream)
    stop = {"signal": None}
    frame_means = [(float(m[0]), float(m[1])) for m in meta.get("frame_means", [])] if resume else []

    def on_signal(signum, _frame):
        stop["signal"] = signum

    def check(s):
        progress(s)
        if stop["signal"] is not None:
            raise Interrupted(stop["signal"])

    last_checkpoint = [time.monotonic()]

    def on_frame(s):
        frames.append(s.t)
        frame_means.append((s.t, float(np.mean(s.h))))
        if time.monotonic() - last_checkpoint[0] >= cfg["run"]["checkpoint_seconds"]:
            m = _meta(cfg, s, False, frames)
            m["frame_means"] = frame_means
            save_checkpoint(out / "checkpoint.npz", s.state(), m)
            last_checkpoint[0] = time.monotonic()

    old = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            old[sig] = signal.signal(sig, on_signal)
        except ValueError:  # not the main thread: no signal handling
            pass
    try:
        silo.run(until=plan["until"], output=out if cfg["run"]["vtk"] else None,
                 every=plan["every"], progress=check, on_frame=on_frame)
    except Interrupted:
        m = _meta(cfg, silo, False, frames)
        m["frame_means"] = frame_means
        save_checkpoint(out / "checkpoint.npz", silo.state(), m)
        raise
    except SimulationError as exc:
        raise SimulationError(f"{exc}; the last good checkpoint is in {out / 'checkpoint.npz'}") \
            from None
    finally:
        progress.close()
        for sig, handler in old.items():
            signal.signal(sig, handler)

    result = metrics(silo, cfg, frame_means)
    m = _meta(cfg, silo, True, frames)
    m["frame_means"] = frame_means
    save_checkpoint(out / "checkpoint.npz", silo.state(), m)
    if cfg["run"]["pictures"]:
        from .plotting import deposit_figure, profiles_figure
        deposit_figure(silo, out / "deposit.png")
        profiles_figure(silo, out / "profiles.png")
    atomic_write_text(out / "metrics.json", json.dumps(result, indent=2, default=float) + "\n")
    return result


def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def metrics(silo, cfg, frame_means=()):
    """Numbers that describe a finished run, in grain sizes and 1/gamma."""
    d, g = silo.mixture.grain_size, silo.mixture.gamma
    w = silo.rise_rate
    measured = math.nan
    tail = [(t, h) for t, h in frame_means if t >= 0.75 * silo.t]
    if len(tail) >= 2:
        ts, hs = np.array(tail).T
        measured = float(np.polyfit(ts, hs, 1)[0])
    front = segregation_front(silo.deposit)
    top = float(silo.h[silo.nx // 2])
    floor = float(silo.deposit.floor[silo.nx // 2])
    lay = layers(silo.deposit, silo.length / 2, min_swing=0.5,
                 y_range=(floor + 0.25 * (top - floor), top))
    balance = silo.mass_balance()
    for sp in balance.values():
        for k in ("poured", "rolling", "deposited"):
            sp[k] = sp[k] / d**2
    return _clean(dict(
        t=silo.t * g, steps=silo.steps, wall_time_s=silo.wall_time, grain_size=d,
        config_hash=config_hash(cfg), mass_balance=balance,
        rise_rate=dict(measured=measured / (d * g), expected=w / (d * g),
                       note="d(mean h)/dt over the last quarter of the run, grain sizes per 1/gamma"),
        segregation_front=dict(y=front["y"] / d, position=front["position"] / d,
                               width=front["width"] / d, phi_wall=front["phi_wall"],
                               phi_pour=front["phi_pour"]),
        layers=dict(x=silo.length / 2 / d, count=lay["count"],
                    wavelength=lay["wavelength"] / d, swing=lay["swing"]),
    ))


def summarise(directory):
    """Lines describing an output directory (for ``fipy-granular info``)."""
    out = Path(directory)
    if not (out / "config.toml").exists():
        raise ConfigError(f"directory = {str(out)!r}: not a fipy-granular output directory "
                          "(no config.toml)")
    cfg = load(out / "config.toml")
    lines = [f"run in {out}",
             f"  mixture: preset {cfg['mixture']['preset']!r}, lambda = {cfg['mixture']['lam']:g}",
             f"  silo: L = {cfg['silo']['length']:g} d, {cfg['silo']['nx']} x {cfg['silo']['ny']} "
             f"cells, geometry {cfg['silo']['geometry']!r}, start {cfg['silo']['initial']!r}"]
    if (out / "checkpoint.npz").exists():
        state, meta = load_checkpoint(out / "checkpoint.npz")
        status = "complete" if meta.get("complete") else "interrupted or running"
        lines.append(f"  state: {status} at t = {meta['t'] * cfg['mixture']['gamma']:.6g} / gamma, "
                     f"{meta['steps']} steps, {len(meta.get('frames', []))} frames")
        if not meta.get("complete"):
            lines.append(f"  resume with: fipy-granular run --resume {out}")
    if (out / "metrics.json").exists():
        m = json.loads((out / "metrics.json").read_text())
        mb = m["mass_balance"]
        lines.append(f"  mass balance: residual {mb['species1']['relative_residual']:.2e} (1), "
                     f"{mb['species2']['relative_residual']:.2e} (2)")
        lines.append(f"  rise rate: {m['rise_rate']['measured']} (expected "
                     f"{m['rise_rate']['expected']:.4g}) d per 1/gamma")
        lines.append(f"  front: width {m['segregation_front']['width']} d; layers at L/2: "
                     f"{m['layers']['count']} pairs, wavelength {m['layers']['wavelength']} d")
        lines.append(f"  {m['steps']} steps in {m['wall_time_s']:.2f} s")
    return lines
