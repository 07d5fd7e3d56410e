"""What a configured run needs of a geometry: the base every geometry's object extends.

A geometry is one folder of :mod:`fipy_granular.geometries` (its schema,
model, kernels, output, measurements and pictures) and one object, an
instance of a :class:`Geometry` subclass in its ``geometry.py``, that the job
(:mod:`fipy_granular.run.job`), the dry run and ``info``
(:mod:`fipy_granular.run.report`), sweeps and the configs ask for everything
that differs between geometries.  Nothing outside ``geometries/`` names a
geometry: it asks the registry (:func:`fipy_granular.geometries.geometry_of`).
"""

import functools
import math

import numpy as np

from ..analysis import clean

__all__ = ["Geometry", "in_units", "fmt", "num", "coordinate_scale", "RISE_SHORT"]

#: a fill whose mean surface rose less than this fraction of ``run.rise`` (the 2-D silo), or
#: which ends with more than this fraction of what it poured still rolling (the cylinder),
#: gets a note (``result_notes``); the rise is approximate (README), within 10-20% in the
#: thin-flow range, so half is far below what was asked
RISE_SHORT = 0.5


class Geometry:
    """The hooks of one geometry; subclasses set the attributes and override what differs.

    Attributes
    ----------
    name : str
        The config section that names the geometry (``[silo]``, ``[cylinder]``...).
    schema_module : module
        Its ``schema.py``: ``SCHEMA`` (``section -> key -> (type, default, help[, unit
        kind])``), ``resolve``, ``estimate``, ``build``.
    path_keys : tuple of str
        Keys whose value may be a path (taken relative to the config or sweep file).
    summary_columns : tuple of str
        Its metrics a sweep's summary table shows (dotted paths into metrics.json).
    metric_kinds : dict or None
        Dimensional metrics -> their unit kind (for the physical values).
    cells_word : str
        What a message calls its surface cells ("cells", "rings").
    """

    name = None
    #: the geometry's schema module: ``SCHEMA``, ``resolve``, ``estimate``, ``build``
    schema_module = None
    path_keys = ()
    summary_columns = ()
    metric_kinds = None
    cells_word = "cells"
    #: keys to lower when a run does not fit in memory
    memory_keys = ()
    #: whether ``fipy-granular init --kind NAME`` can write an example (it resolves alone)
    example = True
    #: sections of its schema a resolved config holds only when they were given (their
    #: absence is the default: the config's hash stays what it was without them)
    optional_sections = ()
    #: the physical metrics (prefixes of their dotted names) that ``info`` shows
    physical_summary = ("t", "rise_rate")
    #: the stepping keys' defaults where they differ from [run]'s (config.run.stepping_notes)
    stepping_defaults = None

    # ---------------------------------------------------------------- configs
    @property
    def schema(self):
        """``section -> key -> entry`` of its configs (the schema module's ``SCHEMA``)."""
        return self.schema_module.SCHEMA

    def schema_for(self, raw):
        """The schema of the config ``raw`` (raw or resolved): :attr:`schema`, unless the
        geometry's configs come in more than one form."""
        return self.schema

    def accompanies(self, raw):
        """The geometries whose section may stand beside this one's in the config ``raw``
        (none: a config describes one geometry)."""
        return ()

    def resolve(self, cfg, base_dir=None):
        """Fill the defaults that depend on other keys and check every value (in place)."""
        self.schema_module.resolve(cfg, base_dir)

    def estimate(self, cfg):
        """Resources of a resolved config before anything is allocated: a dict with
        ``cells``, ``steps``, ``memory_bytes``, ``frame_bytes``, ``checkpoint_bytes``,
        ``frames``, ``disk_bytes``."""
        return self.schema_module.estimate(cfg)

    def build(self, cfg):
        """``(model, plan)`` of a resolved config; the plan has ``until``, ``grain_size``, ``gamma``."""
        return self.schema_module.build(cfg)

    def check_output(self, cfg, out):
        """Refuse (ConfigError) an output directory this config may not write into."""

    def until(self, cfg):
        """The end time of the run (model units)."""
        raise NotImplementedError

    def state_spec(self, cfg):
        """The checkpoint spec of the model ``cfg`` builds, without allocating it."""
        raise NotImplementedError

    def surface_cells(self, cfg):
        """The cells a step updates (the dry run's cost is per such cell and step)."""
        raise NotImplementedError

    def cost_sample(self, cfg):
        """A resolved config like ``cfg`` but small enough to time a few steps of (itself)."""
        return cfg

    def timed_parts(self, cfg, est):
        """What the dry run times: ``[(label, sample, cells, steps)]``, ``sample()`` giving
        ``(model, until)`` of a short run whose cost per cell and step is the part's, of
        ``cells`` cells and about ``steps`` steps.  One part by default: the whole run, on
        its :meth:`cost_sample` (label "")."""
        def sample():
            model, plan = self.build(self.cost_sample(cfg))
            return model, plan["until"]
        return [("", sample, self.surface_cells(cfg), est["steps"])]

    def dry_run_head(self, cfg, est):
        """The first line of ``--dry-run``: the cells."""
        return (f"cells: {self.surface_cells(cfg)} along the surface, {est['cells']:,} in the "
                "bed or deposit")

    # ---------------------------------------------------------------- a run
    def start_outputs(self, cfg):
        """``[(file name, write(path))]`` a run writes beside its ``config.toml`` when it
        starts (and when it is resumed without them): none."""
        return []

    def check_inputs(self, cfg):
        """Checks of a resolved config that need more than its own sections (a discharge's
        fill): run by the dry run, as the run runs them (none by default)."""

    def frame_times(self, cfg, until):
        """The run's frame times, ending at ``until`` (model units): ``run.frames`` equal
        parts (:func:`~fipy_granular.run.controller.frame_times`)."""
        from ..run.controller import frame_times
        return frame_times(until, frames=cfg["run"]["frames"])

    def frame_writers(self, out, frames, cfg, interrupt=None):
        """Handlers ``fn(model)`` that write one frame into ``out`` (``frames``: already written).

        ``interrupt()``, where a writer takes it, is called between the parts of a large
        frame and raises to abandon it (:meth:`~fipy_granular.run.controller.Controller.check_stop`)."""
        from ..io.vtk import VTKSeries
        series = VTKSeries(out, frames=frames, scale=coordinate_scale(cfg))
        return [lambda m: series.write_datasets(m.t, m.frame_datasets())]

    def frame_value(self, model):
        """A number recorded at each frame (its history goes into the metrics)."""
        raise NotImplementedError

    def start_value(self, model):
        """The same number at the start (progress reports the change)."""
        return self.frame_value(model)

    def progress_text(self, model, start):
        """What progress says besides time and steps."""
        raise NotImplementedError

    def metrics(self, model, frame_values, config_hash):
        """The numbers of a finished run, with their units (``metrics.json``)."""
        raise NotImplementedError

    def pictures(self, model, frame_values=(), cfg=None):
        """``[(file name, draw(model, path))]`` written at the end when ``run.pictures``."""
        return []

    def final_outputs(self, model):
        """``[(file name, write(model, path))]`` written at the end with the series."""
        return []

    # ---------------------------------------------------------------- reports
    def summary_lines(self, cfg):
        """Lines of ``fipy-granular info`` about the geometry."""
        raise NotImplementedError

    def metric_lines(self, m):
        """Lines of ``fipy-granular info`` about a finished run's metrics.json."""
        return [mass_balance_line(m)]

    def done_text(self, result):
        """The CLI's closing words on the run's result."""
        return ""

    def notes(self, cfg):
        """One-line notes on a config that runs but may not mean what its user thinks
        (printed by the run and the dry run): by default those of its ``[flow]``
        (:func:`~fipy_granular.config.flow.flow_notes`)."""
        from ..config.flow import flow_notes
        from ..config.run import stepping_notes
        return stepping_notes(cfg, self.stepping_defaults) + flow_notes(cfg)

    def coarser_hint(self, cfg):
        """For a dry run expected to step long: how a coarser default grid would save time
        and what it costs in accuracy (one line), or None."""
        return None

    def result_notes(self, cfg, model, result, start):
        """One-line notes on a finished run whose result falls short of what its config asked
        (``start``: :meth:`start_value` at t = 0): recorded in metrics.json's ``notes`` and
        printed after the closing line, so that such a run does not pass as a plain success.
        None by default."""
        return []

    def regime(self, metrics, cfg):
        """The regime a sweep's summary names for a finished case ("n/a": none defined)."""
        return "failed" if metrics is None else "n/a"


def row_budget_notes(key, rows, height, columns):
    """``[note]`` where a deposit's default rows were made coarser than d/2 by the cell budget
    (:func:`~fipy_granular.numerics.state.default_rows`), else ``[]``; ``key`` names the rows'
    key (``silo.ny``), ``height`` is in grain sizes."""
    from ..numerics.state import ROW_BUDGET, default_rows
    fine = default_rows(height)
    if rows >= fine or rows != default_rows(height, columns=columns):
        return []
    return [f"{key} = {rows}: rows of {height / rows:.3g} d, not d/2 ({columns:,} x {fine:,} "
            f"cells would pass the default budget of {ROW_BUDGET:,}); the layers' wavelength "
            "moved by 0.2% in the 2-D cell's study, their recorded contrast blurs a little (README, 'The grid "
            f"follows the width'); give {key} to choose"]


def flow_lines(cfg):
    """The [flow] section's line for ``info`` (none without it: the paper's thin flow); the
    thin law's line leaves out the shear rate it does not use."""
    f = cfg.get("flow")
    if f is None:
        return []
    unit = {"exchange_depth": " d", "shear_rate": " gamma", "stop_angle": " degrees",
            "percolation_speed": " v", "start_angle": " degrees"}
    given = ", ".join(f"{k} = {v:g}{unit.get(k, '')}" if isinstance(v, float)
                      else f"{k} = {v}" for k, v in f.items()
                      if v is not None and k != "law"
                      and not (k == "shear_rate" and f["law"] == "thin"))
    return [f"  flow: {f['law']} law" + (f" ({given})" if given else "")]


def mass_balance_line(m):
    """The mass-balance line of ``info`` (every geometry has it)."""
    mb = m["mass_balance"]
    return (f"  mass balance: relative residual {fmt(mb['species1']['relative_residual'], 2)} "
            f"(species 1), {fmt(mb['species2']['relative_residual'], 2)} (species 2)")


def in_units(cfg, pictures):
    """``pictures`` (``[(name, draw)]``), each draw given ``units=`` the record of ``cfg``.

    Only a config with physical units (a ``[units]`` section giving the grain
    size) changes them; otherwise the draw functions come back as they are.
    """
    if not (isinstance(cfg, dict) and cfg.get("units")):
        return pictures
    from ..config.units import has_units, record_of
    record = record_of(cfg)
    if not has_units(record):
        return pictures
    return [(name, functools.partial(draw, units=record)) for name, draw in pictures]


def coordinate_scale(cfg):
    """The factor of the series' point coordinates of a config: 1 (the points in grain
    units, as always) unless ``run.coordinates = "physical"``, then the metres of the
    model's length unit: the ``[units]`` grain size over the mixture's ``v / gamma`` (1 in
    a resolved config, whose lengths are grain sizes).  The frames, the cylinder's 3-D view
    and the drum's series all take it; arrays and times are not scaled."""
    if not isinstance(cfg, dict) or (cfg.get("run") or {}).get("coordinates") != "physical":
        return 1.0
    from ..config.units import record_of
    record = record_of(cfg)
    m = cfg.get("mixture") or {}
    return float(record["grain_size"]) * float(m.get("gamma", 1.0)) / float(m.get("v", 1.0))


def num(value, spec=".3g"):
    """A number of a closing line, or "n/a" where the run has none (a null metric)."""
    return "n/a" if value is None else format(value, spec)


def fmt(value, digits=3):
    """A number of an ``info`` line, or "none" (null or not finite)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "none"
    return f"{value:.{digits}g}"


def rise_rate(frame_means, t_end):
    """The slope of a straight line through the frames ``(t, value)`` of the last quarter of
    a run ending at ``t_end`` (NaN with fewer than two): the measured rise rate."""
    tail = [(t, h) for t, h in frame_means if t >= 0.75 * t_end]
    if len(tail) >= 2:
        ts, hs = np.array(tail, dtype=float).T
        span = float(np.ptp(ts))
        if span > 0:
            if 1e-100 < span and float(np.max(np.abs(ts))) < 1e100:
                slope = float(np.polyfit(ts, hs, 1)[0])
            else:  # times whose squares under- or overflow (run.duration = 1e-300): LAPACK
                # failed on them; fitted on the times scaled to [0, 1]
                with np.errstate(all="ignore"):
                    slope = float(np.polyfit((ts - ts[0]) / span, hs, 1)[0]) / span
            return (slope if math.isfinite(slope) else math.nan), ts
    return math.nan, None


__all__ += ["mass_balance_line", "rise_rate", "clean"]
