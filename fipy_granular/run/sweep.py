"""Parameter sweeps on Dask: many configured runs, one directory and one table row each.

A sweep file (TOML)::

    mode = "product"          # or "zip": the axes advance together
    vtk = false               # write each case's ParaView series too
    [base]                    # a run config (same schema as `fipy-granular run`)
    mixture = { preset = "stratification" }
    run = { rise = 20.0 }
    [axes]                    # "section.key" = [values]
    "mixture.lam" = [4.0, 12.0]
    "feed.J1" = [0.25, 0.5]

Each case is the base config with one value from each axis; its directory
``cases/<id>`` is named by a hash of the case's resolved config, and holds
the case's ``config.toml``, ``metrics.json`` (and ParaView series if asked).
Cases run as Dask tasks: on a ``dask.distributed.LocalCluster`` (one
single-threaded worker process per core) or on any existing cluster.  A
re-run skips finished cases and resumes or restarts unfinished ones; a
failing case is recorded with its error and does not stop the others.  The
summary is ``summary.csv`` and ``summary.nc`` (an xarray Dataset indexed by
the swept axes).
"""

import copy
import itertools
import json
import math
import os
from pathlib import Path

from ..config.api import config_hash, resolve, schema_of
from ..config.base import shown
from ..config.files import read_toml
from ..config.floors import geometry_source
from ..errors import CheckpointError, ConfigError
from ..io.jsonfile import read_json
from ..geometries import GEOMETRIES, all_geometries, geometry_of
from ..errors import quote
from .sweep_control import CaseProgress, StopFlag, check_workers, connect, kill_workers

#: most cases a sweep may have (checked before the cases are listed)
MAX_CASES = 10000

__all__ = ["load_sweep", "expand_cases", "sweep", "run_case", "summary_columns", "MAX_CASES"]

#: metric columns of every geometry's summary table (dotted paths into metrics.json);
#: each geometry adds its own (:attr:`~fipy_granular.geometries.base.Geometry.summary_columns`)
COMMON_COLUMNS = ("rise_rate.measured", "steps", "wall_time_s",
                  "mass_balance.species1.relative_residual",
                  "mass_balance.species2.relative_residual")


def summary_columns():
    """The metric columns of a sweep's summary: every geometry's own, then the common ones
    (NaN where a case's geometry has none)."""
    own = [c for geo in all_geometries() for c in geo.summary_columns]
    return tuple(own) + COMMON_COLUMNS


def _flatten_axes(axes, prefix="", depth=0):
    """``{"mixture": {"lam": [..]}}`` or ``{"mixture.lam": [..]}`` -> ``{"mixture.lam": [..]}``."""
    if not isinstance(axes, dict):
        raise ConfigError(f"sweep.axes = {quote(axes)}: must be a table of \"section.key\" = "
                          "[values]")
    out = {}
    for key, value in axes.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            if depth >= 2:
                raise ConfigError(f"sweep.axes.{_plain(path)}: not a config key (section.key)")
            out.update(_flatten_axes(value, prefix=f"{path}.", depth=depth + 1))
        else:
            out[path] = value
    return out


def _plain(name):
    text = str(name)
    return text if len(text) <= 60 and text.replace(".", "").replace("_", "").isalnum() \
        else quote(text)


def _kind(value):
    """The type class of an axis value: numbers (int or float) mix, nothing else does."""
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    return type(value).__name__


def _error_line(exc):
    """One line ``Type: message`` of any exception (even one whose str() fails)."""
    try:
        text = str(exc)
    except Exception:  # noqa: BLE001 - a hostile __str__
        text = ""
    lines = [line for line in text.splitlines() if line.strip()]
    line = f"{type(exc).__name__}: {lines[0] if lines else ''}".rstrip(": ")
    return line if len(line) <= 300 else line[:280] + f"... ({len(line)} characters)"


def _absolute_geometry(value, base_dir):
    """A path geometry as the absolute path the config resolves it to (names unchanged)."""
    if not isinstance(value, str):
        return value
    try:
        return geometry_source(value, base_dir)[1]
    except ConfigError:
        return value  # resolve reports it


def load_sweep(source, base_dir=None):
    """Read and check a sweep (a TOML path or a dict); returns a normalised dict.

    A sweep file gets the checks of a config file (:func:`read_toml`: a regular
    UTF-8 file of at most 1 MiB).  Every case is resolved here, so a bad value
    of an axis fails at load naming the axis and the value.  A floor file
    given as a path (a geometry's ``path_keys``) is taken relative to the
    sweep file's folder (or ``base_dir``) and stored absolute.
    """
    return _load(source, base_dir)[0]


def _load(source, base_dir=None):
    """:func:`load_sweep`: the spec, and the resolved config of every case (resolved once)."""
    if isinstance(source, (str, os.PathLike)):
        raw = read_toml(source, what="sweep")
        if base_dir is None:
            base_dir = Path(os.fspath(source)).parent
    elif isinstance(source, dict):
        raw = copy.deepcopy(source)
    else:
        raise ConfigError(f"sweep = {quote(source)}: must be a path to a TOML file or a table")
    known = {"mode", "vtk", "base", "axes"}
    for key in raw:
        if key not in known:
            import difflib
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(f"sweep.{_plain(key)}: unknown key{hint}; "
                              f"known: {', '.join(sorted(known))}")
    mode = raw.get("mode", "product")
    if mode not in ("product", "zip"):
        raise ConfigError(f"sweep.mode = {quote(mode)}: must be 'product' or 'zip'")
    vtk = raw.get("vtk", False)
    if not isinstance(vtk, bool):
        raise ConfigError(f"sweep.vtk = {quote(vtk)}: must be true or false")
    base = raw.get("base", {})
    if not isinstance(base, dict):
        raise ConfigError(f"sweep.base = {quote(base)}: must be a table (a run config)")
    axes = _flatten_axes(raw.get("axes", {}))
    if not axes:
        raise ConfigError("sweep.axes: give at least one axis, e.g. \"mixture.lam\" = [4.0, 12.0]")
    # the axes name keys of the base's kind of model (or of a geometry section they add)
    kinds_named = {p.split(".")[0] for p in axes} & set(GEOMETRIES)
    _, schema = schema_of({**{k: {} for k in kinds_named}, **base})
    for path, values in axes.items():
        parts = path.split(".")
        if len(parts) != 2 or parts[0] not in schema or parts[1] not in schema[parts[0]]:
            raise ConfigError(f"sweep.axes.{_plain(path)}: not a config key (section.key)")
        if not isinstance(values, list) or not values:
            raise ConfigError(f"sweep.axes.{path} = {quote(values)}: must be a non-empty list")
        kinds = sorted({_kind(v) for v in values})
        if any(k not in ("boolean", "number", "string") for k in kinds):
            raise ConfigError(f"sweep.axes.{path} = {quote(values)}: values must be numbers, "
                              "strings or booleans")
        if len(kinds) > 1:
            raise ConfigError(f"sweep.axes.{path} = {shown(values)}: mixed types "
                              f"({', '.join(kinds)}); give values of one type")
    if mode == "zip" and len({len(v) for v in axes.values()}) > 1:
        raise ConfigError("sweep.axes: with mode = 'zip' every axis needs the same length "
                          f"(got {', '.join(f'{k}: {len(v)}' for k, v in axes.items())})")
    count = (len(next(iter(axes.values()))) if mode == "zip"
             else math.prod(len(v) for v in axes.values()))
    if count > MAX_CASES:
        raise ConfigError(f"sweep.axes: {count} cases, more than the limit of {MAX_CASES}")
    # path geometries: absolute, so that the spec means the same from any directory
    for geo in all_geometries():
        for path_key in geo.path_keys:
            section, key = path_key.split(".")
            if isinstance(base.get(section), dict) and key in base[section]:
                base[section][key] = _absolute_geometry(base[section][key], base_dir)
            if path_key in axes:
                axes[path_key] = [_absolute_geometry(v, base_dir) for v in axes[path_key]]
    spec = dict(mode=mode, vtk=vtk, base=base, axes=axes)
    return spec, _resolve_cases(spec, base_dir)


def _resolve_cases(spec, base_dir=None):
    """Every case's resolved config; a ConfigError names the axis and value to blame."""
    out = []
    for values, raw in expand_cases(spec):
        try:
            out.append(resolve(raw, base_dir=base_dir))
        except ConfigError as exc:
            text = str(exc)
            key = text.split(" ", 1)[0].split(":", 1)[0]
            if key in values:
                raise ConfigError(f"sweep.axes.{key} = {quote(values[key])}: {text}") from None
            section, _, name = key.partition(".")
            combined = key == "mixture.preset" and any(k.startswith("mixture.") for k in values)
            if not combined and isinstance(spec["base"].get(section), dict) \
                    and name in spec["base"][section]:
                raise ConfigError(f"sweep.base: {text}") from None
            # a check that several keys enter (a case inequality, the memory, the steps)
            swept = ", ".join(f"{k} = {quote(v)}" for k, v in values.items())
            raise ConfigError(f"sweep case ({swept}): {text}") from None
    return out


def expand_cases(spec):
    """The cases of a sweep: ``[(values, raw_config), ...]`` with ``values`` per axis."""
    names = list(spec["axes"])
    combos = (zip(*spec["axes"].values()) if spec["mode"] == "zip"
              else itertools.product(*spec["axes"].values()))
    cases = []
    for combo in combos:
        cfg = copy.deepcopy(spec["base"])
        for name, value in zip(names, combo):
            section, key = name.split(".")
            cfg.setdefault(section, {})[key] = value
        cfg.setdefault("run", {})["vtk"] = spec["vtk"]
        cases.append((dict(zip(names, combo)), cfg))
    return cases


def run_case(raw_cfg, directory):
    """Run one case into ``directory`` (a Dask task); never raises.

    Returns ``{"status": "done" | "failed", "metrics": ..., "error": ..., "before": bool}``.
    A case finished before with the same config is done (``before``: not run again); an
    unfinished one is
    resumed from its checkpoint (or restarted if it has none).
    """
    from .job import run_resolved
    out = Path(directory)
    try:
        cfg = resolve(raw_cfg)  # in the worker: the case's config, checked
        done = out / "metrics.json"
        if os.path.lexists(done):
            try:  # untrusted: a FIFO, a huge or deeply nested file is not a finished case
                metrics = read_json(done)
            except CheckpointError:
                metrics = None
            if (isinstance(metrics, dict) and metrics.get("config_hash") == config_hash(cfg)
                    and _complete(out)):
                return dict(status="done", metrics=metrics, error="", before=True)
        resume = (out / "checkpoint.npz").exists() and (out / "config.toml").exists()
        try:
            metrics = run_resolved(cfg, output=out, resume=resume, overwrite=not resume,
                                   quiet=True)
        except Exception:  # noqa: BLE001 - an unusable partial directory: start again
            if not resume:
                raise
            metrics = run_resolved(cfg, output=out, overwrite=True, quiet=True)
        (out / "error.txt").unlink(missing_ok=True)
        return dict(status="done", metrics=metrics, error="")
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        message = _error_line(exc)
        _record_error(out, message)
        return dict(status="failed", metrics=None, error=message)


def _complete(out):
    """Whether the case in ``out`` is marked complete (its checkpoint's mark, written after
    its metrics and pictures): a case stopped between its metrics.json and that mark is
    resumed, not counted done (its pictures were missing)."""
    from .resume import resume_state
    try:
        _, _, meta = resume_state(None, out)
    except Exception:  # noqa: BLE001 - unreadable: not complete
        return False
    return meta.get("complete") is True


def _record_error(out, message):
    """``error.txt`` in a case directory that is the package's own (made so if missing)."""
    from ..io.atomic import atomic_write_text
    from ..io.outdir import OutputDirectory, directory_state
    try:
        state = directory_state(out)
        if state in ("missing", "empty"):
            with OutputDirectory(out, "new", kind="run"):
                atomic_write_text(out / "error.txt", message + "\n")
        elif state == "own":
            atomic_write_text(out / "error.txt", message + "\n")
    except Exception:  # noqa: BLE001 - the error is in the summary all the same
        pass


def _get(metrics, path):
    value = metrics
    for part in path.split("."):
        if not isinstance(value, dict) or part not in value:
            return math.nan
        value = value[part]
    return math.nan if value is None else value


def _summary(spec, cases, results, ids, resolved):
    import pandas as pd
    rows = []
    for (values, raw), res, cid, cfg in zip(cases, results, ids, resolved):
        row = dict(case=cid, **values, status=res["status"], error=res["error"],
                   finished="before" if res.get("before") else
                   ("now" if res["status"] == "done" else ""))
        m = res["metrics"]
        for col in summary_columns():
            row[col] = math.nan if m is None else _get(m, col)
        row["regime"] = geometry_of(cfg if cfg is not None else raw).regime(m, cfg)
        rows.append(row)
    table = pd.DataFrame(rows)
    names = list(spec["axes"])
    if spec["mode"] == "product":
        ds = table.set_index(names).to_xarray()
    else:
        ds = table.set_index("case").to_xarray()
        ds = ds.set_coords(names)
    # each metric's unit and meaning, as its metrics.json says (the first case that has it)
    units = {}
    for res in results:
        for col, text in ((res.get("metrics") or {}).get("units") or {}).items():
            units.setdefault(col, text)
    for col in summary_columns():
        if col in ds and isinstance(units.get(col), str):
            ds[col].attrs["units"] = units[col]
    return table, ds


def _write_summary(out, table, ds):
    from ..io.atomic import atomic_write_bytes, atomic_write_text
    atomic_write_text(out / "summary.csv", table.to_csv(index=False))
    clean = ds.copy()
    for name, var in clean.data_vars.items():  # netCDF3 has no object dtype
        if var.dtype == object:
            clean[name] = var.astype(str)
    clean.attrs["columns"] = ", ".join(summary_columns())
    atomic_write_bytes(out / "summary.nc", clean.to_netcdf(engine="scipy"))


def sweep(spec, output="sweep-output", client=None, workers=None, scheduler=None,
          progress=True):
    """Run every case of a sweep on Dask; returns the summary as an xarray Dataset.

    Parameters
    ----------
    spec : path or dict
        A sweep file or its contents (see the module docstring).
    output : path
        Directory of the sweep: ``cases/<id>/``, ``summary.csv``, ``summary.nc``.
    client : dask.distributed.Client, optional
        Run on this client's cluster.
    workers : int, optional
        Size of the LocalCluster started when no client or scheduler is given
        (default: one single-threaded worker process per core).
    scheduler : str, optional
        Address of an existing Dask scheduler to connect to.
    progress : bool
        A progress bar (or log lines) over cases.
    """
    if workers is not None:
        workers = check_workers(workers)
    spec, resolved = _load(spec)  # every case resolved once: a bad one fails here, before any run
    ids = [config_hash(cfg)[:12] for cfg in resolved]
    # the resolved configs run (path geometries absolute)
    cases = [(values, cfg) for (values, _), cfg in zip(expand_cases(spec), resolved)]
    out = Path(output)
    from ..io.outdir import OutputDirectory, state_or_refusal
    # a sweep directory is the package's own and locked by this driver for the whole sweep:
    # a re-run continues it (cases finished before are not run again), a second sweep on it
    # is refused
    mode = "resume" if state_or_refusal(out) == "own" else "new"
    OutputDirectory(out, mode, kind="sweep").check()  # refused before a scheduler is tried
    own_client = None
    if client is None and scheduler is not None:  # before the directory: nothing written
        client = own_client = connect(scheduler)   # for an address that does not answer
    try:
        with OutputDirectory(out, mode, kind="sweep"):
            return _run_sweep(spec, cases, resolved, ids, out, client, workers, progress)
    finally:
        if own_client is not None:
            own_client.close()


def _run_sweep(spec, cases, resolved, ids, out, client, workers, progress):
    (out / "cases").mkdir(exist_ok=True)
    from ..io.atomic import atomic_write_text
    atomic_write_text(out / "sweep.json", json.dumps(spec, indent=2, default=str))
    with StopFlag() as stop:
        ds = _run_cases(cases, resolved, ids, out, client, workers, progress, stop, spec)
    if stop.signum is not None:  # asked after the last case, while the summary was written
        raise KeyboardInterrupt
    return ds


def _run_cases(cases, resolved, ids, out, client, workers, progress, stop, spec):
    import time
    from dask.distributed import Client, LocalCluster
    # what the summary needs is loaded now, not when a stop asks for the summary at once
    import importlib
    for name in ("pandas", "xarray", "scipy.io"):  # scipy.io: xarray's netCDF engine
        importlib.import_module(name)
    own_cluster = own_client = quiet_level = None
    results = [None] * len(cases)
    bar = CaseProgress(len(cases), enabled=progress)
    futures = {}
    try:
        if client is None:  # a local cluster of at most one worker per case
            stop.check()
            n = min(workers or os.cpu_count() or 1, max(len(cases), 1))
            own_cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
            client = own_client = Client(own_cluster)
        for k, ((_, raw), cid) in enumerate(zip(cases, ids)):
            stop.check()
            fut = client.submit(run_case, raw, str((out / "cases" / cid).resolve()),
                                key=f"fipy-granular-case-{cid}-{k}", pure=False)
            futures[fut] = k
        pending = dict(futures)
        while pending:
            stop.check()
            ready = [fut for fut in pending if fut.done()]
            if not ready:
                time.sleep(0.05)
                continue
            for fut in ready:
                k = pending.pop(fut)
                try:
                    results[k] = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker, say
                    results[k] = dict(status="failed", metrics=None, error=_error_line(exc))
                if not isinstance(results[k], dict) or "status" not in results[k]:
                    results[k] = dict(status="failed", metrics=None,
                                      error=f"case returned {quote(results[k])}")
                bar.update(results[k]["status"])
    except KeyboardInterrupt:
        for fut in futures:
            fut.cancel()
        if own_cluster is not None:
            quiet_level = kill_workers(own_cluster)
        raise
    finally:
        bar.close()
        done = [r if r is not None else dict(status="not run", metrics=None, error="")
                for r in results]
        table, ds = _summary(spec, cases, done, ids, resolved)
        _write_summary(out, table, ds)
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
        if quiet_level is not None:
            import logging
            logging.getLogger("distributed.nanny").setLevel(quiet_level)
    return ds
