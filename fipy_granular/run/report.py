"""What a run would cost (``--dry-run``) and what an output directory holds (``info``)."""

import os
import time
from pathlib import Path

from ..config.api import load, resolve
from ..config.physical import physical_values
from ..config.units import record_of
from ..errors import CheckpointError, ConfigError, quote
from ..geometries import geometry_of
from ..geometries.base import fmt
from ..io.checkpoint import load_checkpoint
from ..io.jsonfile import read_json
from ..io.names import read_marker
from ..io.outdir import in_use
from .resume import checkpoint_bytes

__all__ = ["dry_run", "measure_cost", "time_sample", "summarise"]


def dry_run(cfg=None, measure=True):
    """What a run would cost, without running it: lines for ``fipy-granular run --dry-run``.

    Cells, steps (an estimate from the step limits), memory, disk per frame
    and in all, and the expected time from a cost per cell and step measured
    here on a short piece of the same fill (at most 2000 cells wide), its
    kernels compiled first; a run of several parts (a fill, then its
    discharge) has each part timed on its own sample
    (:meth:`~fipy_granular.geometries.base.Geometry.timed_parts`).
    """
    cfg = resolve(cfg)
    geo = geometry_of(cfg)
    geo.check_inputs(cfg)  # refused as the run refuses it
    est = geo.estimate(cfg)
    r = cfg["run"]
    lines = [geo.dry_run_head(cfg, est),
             f"steps: about {est['steps']:,.0f} (duration "
             f"{geo.until(cfg) * cfg['mixture']['gamma']:.6g} / gamma)",
             f"memory: about {est['memory_bytes'] / 1e6:,.1f} MB",
             f"disk: at most {est['frame_bytes'] / 1e6:,.2f} MB per frame x "
             f"{est.get('frames', r['frames']) + 1} "
             f"frames{'' if r['vtk'] else ' (run.vtk = false: none written)'}, checkpoint "
             f"{est['checkpoint_bytes'] / 1e6:,.2f} MB; at most "
             f"{est['disk_bytes'] / 1e6:,.1f} MB in all (uncompressed; the frames are "
             "compressed, often several times smaller)"]
    lines += [f"note: {n}" for n in geo.notes(cfg)]
    if measure:  # each part of the run on its own sample, its kernels compiled first
        parts = [(label, time_sample(*sample()), n, steps)
                 for label, sample, n, steps in geo.timed_parts(cfg, est)]
        total = sum(cost * n * steps for _, cost, n, steps in parts)
        each = "; ".join(f"{label}{': ' if label else ''}{cost * 1e9:.0f} ns per cell and step"
                         + (f" x {n:,} cells x {steps:,.0f} steps" if len(parts) > 1 else "")
                         for label, cost, n, steps in parts)
        lines.append(f"expected time: about {total:,.1f} s of stepping, frames and pictures "
                     f"aside ({each}, measured now)")
        hint = geo.coarser_hint(cfg) if total > SLOW_SECONDS else None
        if hint:
            lines.append(f"note: {hint}")
    return lines


#: seconds of expected stepping past which a dry run says how a coarser grid would save time
SLOW_SECONDS = 1800.0


def measure_cost(cfg, seconds=0.3):
    """Wall seconds per surface cell and step of this config's run, measured on a short run.

    Measured on the geometry's sample of the config (:meth:`Geometry.cost_sample`:
    the silo's is a piece at most 2000 cells wide, the cost per cell and step
    being flat in nx).
    """
    geo = geometry_of(cfg)
    model, plan = geo.build(geo.cost_sample(cfg))
    return time_sample(model, plan["until"], seconds)


def time_sample(model, until, seconds=0.3):
    """Wall seconds per cell and step of ``model`` stepping towards ``until`` for about
    ``seconds``, its kernels compiled (or loaded) first: the first call is not timed."""
    model.advance(model.t, max_steps=0)  # compile (or load) the kernels before timing
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds and model.t < until:
        steps += model.advance(until, max_steps=200)
    return (time.perf_counter() - start) / max(steps, 1) / model.cells


def summarise(directory):
    """Lines describing an output directory (for ``fipy-granular info``), units with numbers."""
    out = Path(directory)
    if not out.exists():  # a dangling link too
        raise ConfigError(f"directory = {quote(str(out))}: does not exist")
    if not out.is_dir():
        raise ConfigError(f"directory = {quote(str(out))}: not a directory")
    if (read_marker(out) or {}).get("kind") == "sweep":
        return _sweep_lines(out)
    if not (out / "config.toml").is_file():
        raise ConfigError(f"directory = {str(out)!r}: not a fipy-granular output directory "
                          "(no config.toml)")
    cfg = load(out / "config.toml")
    kind = geometry_of(cfg)
    g = cfg["mixture"]["gamma"]
    lines = [f"run in {out}",
             f"  mixture: preset {cfg['mixture']['preset']!r}, lambda = "
             f"{cfg['mixture']['lam']:g}"] + kind.summary_lines(cfg)
    if (out / "checkpoint.npz").is_file():
        spec = kind.state_spec(cfg)
        try:
            state, meta = load_checkpoint(out / "checkpoint.npz", spec=spec,
                                          max_bytes=checkpoint_bytes(spec))
        except CheckpointError as exc:
            lines.append(f"  checkpoint: unusable ({exc})")
        else:
            status = ("complete" if meta.get("complete") is True else
                      "running (another process holds its lock)" if in_use(out) else
                      "interrupted")
            lines.append(f"  state: {status} at t = {state['t'] * g:.1f} / gamma, "
                         f"{state['steps']} steps, {len(meta.get('frames', []))} frames")
            if meta.get("complete") is not True and not in_use(out):
                lines.append(f"  resume with: fipy-granular run --resume {out}")
    metrics, why = None, None
    if os.path.lexists(out / "metrics.json"):
        try:
            metrics = read_json(out / "metrics.json")
            if not isinstance(metrics, dict):
                raise CheckpointError("metrics.json: not a JSON object")
        except CheckpointError as exc:
            metrics, why = None, str(exc)
    if why is not None:
        lines.append(f"  {why}")
    elif metrics is not None:
        try:
            lines += kind.metric_lines(metrics)
            lines += [f"  note: {n}" for n in metrics.get("notes", []) if isinstance(n, str)]
            lines.append(f"  {metrics['steps']} steps; {fmt(metrics['wall_time_s'])} s computing"
                         + (f", {fmt(metrics['elapsed_s'])} s in all"
                            if metrics.get("elapsed_s") is not None else ""))
        except (ValueError, KeyError, TypeError) as exc:
            lines.append(f"  metrics.json: unreadable ({type(exc).__name__})")
    if "units" in cfg:
        record = record_of(cfg)
        lines.append("  in physical units: " + ", ".join(
            f"{k} = {v['value']:.4g} {v['unit']}"
            for k, v in physical_values(record, cfg).items()))
        try:
            phys = (metrics or {}).get("physical", {})
            keep = [k for k in phys if k.startswith(kind.physical_summary)]
            lines.append("  results in physical units: " + ", ".join(
                f"{k} = {phys[k]['value']:.4g} {phys[k]['unit']}" for k in keep
                if isinstance(phys[k], dict) and phys[k].get("value") is not None))
        except (ValueError, KeyError, TypeError, AttributeError):
            pass
    return lines


def _sweep_lines(out):
    """What a sweep directory holds: its cases and their status (from its summary.csv)."""
    import csv
    lines = [f"sweep in {out}" + (" (running: another process holds its lock)"
                                  if in_use(out) else "")]
    cases = out / "cases"
    n = sum(1 for p in cases.iterdir() if p.is_dir()) if cases.is_dir() else 0
    lines.append(f"  {n} case directories in {cases}")
    summary = out / "summary.csv"
    try:
        if not summary.is_file() or summary.stat().st_size > 64 * 2**20:
            raise OSError("no summary.csv")
        with open(summary, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, csv.Error, UnicodeError) as exc:
        lines.append(f"  summary: none readable ({exc}); run the sweep again to write it")
        return lines
    counts = {}
    for row in rows:
        counts[row.get("status", "?")] = counts.get(row.get("status", "?"), 0) + 1
    lines.append("  summary.csv: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
                 + f" of {len(rows)} cases; regimes: " + ", ".join(sorted(
                     {row.get("regime", "?") for row in rows})))
    return lines
