"""What a configured run needs of each kind of model, in one place.

A config names its geometry by the section it holds: ``[silo]`` (the paper's
2-D cell, :class:`~fipy_granular.silo.Silo`; the default), and the other
kinds registered here.  For each kind this module says how to build the
model from a resolved config, what its checkpoint holds (without building
it), what a frame of its ParaView series holds, how its run is measured and
drawn, and what progress says.  The job (:mod:`fipy_granular.job`) and the
time controller know nothing else of a model, so a new geometry plugs in by
adding one :class:`Kind` here.
"""

import functools
import math

import numpy as np

__all__ = ["Kind", "KINDS", "kind_of"]


class Kind:
    """The silo kind; other kinds subclass it and override what differs.

    Attributes
    ----------
    name : str
        The config section that names the kind.
    """

    name = "silo"

    #: dimensional metrics -> their kind, for the physical values (None: the 2-D silo's)
    metric_kinds = None

    def build(self, cfg):
        """The model of a resolved config and its plan (``until``, ``grain_size``, ``gamma``)."""
        from .config import build
        return build(cfg)

    def state_spec(self, cfg):
        """The checkpoint spec of the model ``cfg`` builds, without allocating it."""
        from .silo import Silo
        fake = Silo.__new__(Silo)
        fake.nx, fake.ny = cfg["silo"]["nx"], cfg["silo"]["ny"]
        return Silo.state_spec(fake)

    def until(self, cfg):
        """The end time of the run (model units)."""
        from .config import _plan
        return _plan(cfg)["duration"] / cfg["mixture"]["gamma"]

    def datasets(self, model):
        """The datasets of one frame of the ParaView series."""
        from .io.vtk import silo_datasets
        return silo_datasets(model)

    def frame_writers(self, out, frames, cfg):
        """Handlers ``fn(model)`` that write one frame into ``out`` (``frames``: already written).

        The silo honours ``run.output`` ("vtk": a ``.pvd`` series of ``.vti``/``.vtp``;
        "xdmf": one XDMF + HDF5 series of the deposit, the surface line in VTK),
        ``run.precision`` and ``run.fields``; other kinds write their VTK series.
        """
        from .io.vtk import VTKSeries, silo_datasets, surface_dataset
        r = cfg["run"]
        fields = None if r.get("fields", "all") == "all" else r["fields"]
        precision = r.get("precision", "float64")
        if r.get("output", "vtk") == "xdmf":
            from .io.xdmf import XDMFSeries
            deposit = XDMFSeries(out, frames=frames, precision=precision, fields=fields)
            line = VTKSeries(out, frames=frames)
            return [deposit.write_silo,
                    lambda m: line.write_datasets(m.t, {"surface": surface_dataset(m)})]
        series = VTKSeries(out, frames=frames)
        return [lambda m: series.write_datasets(m.t, silo_datasets(m, precision, fields))]

    def frame_value(self, model):
        """A number recorded at each frame (the mean surface height), for the metrics."""
        return float(np.mean(model.h))

    def start_value(self, model):
        """The same number at the start (progress reports the change)."""
        return float(np.mean(model.h))

    def progress_text(self, model, start):
        """What progress says besides time and steps."""
        d = model.mixture.grain_size
        return f"mean rise {(float(np.mean(model.h)) - start) / d:.1f} d"

    def metrics(self, model, frame_values, config_hash):
        """The numbers of a finished run, with their units."""
        from .analysis import run_metrics
        return run_metrics(model, frame_values, config_hash=config_hash)

    def pictures(self, model, frame_values=(), cfg=None):
        """``[(file name, draw(model, path))]`` written at the end when ``run.pictures``.

        With ``cfg``, the resolved config of the run: if it used physical
        units (``[units]``), lengths are drawn in mm or cm; else in grain sizes.
        """
        from .plotting import deposit_figure, profiles_figure
        return _in_units(cfg, [("deposit.png", deposit_figure),
                               ("profiles.png", profiles_figure)])

    def final_outputs(self, model):
        """``[(file name, write(model, path))]`` written at the end with the series."""
        return []

    def summary_lines(self, cfg):
        """Lines of ``fipy-granular info`` about the geometry."""
        s = cfg["silo"]
        return [f"  silo: L = {s['length']:g} d, {s['nx']} x {s['ny']} cells, geometry "
                f"{s['geometry']!r}, start {s['initial']!r}", "  " + _feed_text(cfg)]

    def metric_lines(self, m):
        """Lines of ``fipy-granular info`` about a finished run's metrics.json."""
        mb, lay, front, rise = (m["mass_balance"], m["layers"], m["segregation_front"],
                                m["rise_rate"])
        return [
            f"  mass balance: relative residual {_fmt(mb['species1']['relative_residual'], 2)} "
            f"(species 1), {_fmt(mb['species2']['relative_residual'], 2)} (species 2)",
            f"  rise rate: {_fmt(rise['measured'])} d per 1/gamma (expected "
            f"{_fmt(rise['expected'])})",
            f"  segregation front: width {_fmt(front['width'])} d at height {_fmt(front['y'])} d",
            f"  layers at x = {_fmt(lay['x'])} d: {lay['count']} pairs, wavelength "
            f"{_fmt(lay['wavelength'])} d"]

    def done_text(self, result):
        """The CLI's closing words on the run's result."""
        lay = result["layers"]
        return (f"layer pairs at x = {lay['x']:g} d, heights {lay['y_from']:.3g}-"
                f"{lay['y_to']:.3g} d (swing >= {lay['min_swing']:g}): {lay['count']}")


class _VTKKind(Kind):
    """A kind whose frames are one VTK series of :meth:`datasets`."""

    def frame_writers(self, out, frames, cfg):
        from .io.vtk import VTKSeries
        series = VTKSeries(out, frames=frames)
        return [lambda m: series.write_datasets(m.t, self.datasets(m))]


class DrumKind(_VTKKind):
    """The thin rotating drum (:class:`~fipy_granular.drum.Drum`), config section ``[drum]``."""

    name = "drum"

    def build(self, cfg):
        from .config import build_drum
        return build_drum(cfg)

    def state_spec(self, cfg):
        return self.build(cfg)[0].state_spec()  # the bed grid is small: build it

    def until(self, cfg):
        from .config import _drum_duration
        return _drum_duration(cfg) / cfg["mixture"]["gamma"]

    def datasets(self, model):
        from .io.vtk_drum import datasets
        return datasets(model)

    def frame_value(self, model):
        """The segregation index (recorded at each frame: its history)."""
        return float(model.segregation_index())

    def start_value(self, model):
        return float(model.segregation_index())

    def progress_text(self, model, start):
        return f"{model.rotations:.2f} rotations, segregation index {model.segregation_index():.3f}"

    def _history(self, model, frame_values):
        return [(t / model.period, v) for t, v in frame_values]

    def metrics(self, model, frame_values, config_hash):
        from .drum import metrics
        out = metrics(model, self._history(model, frame_values))
        out["config_hash"] = config_hash
        return _clean(out)

    def pictures(self, model, frame_values=(), cfg=None):
        from .plotting_drum import animation, drum_figure, segregation_figure
        history = self._history(model, frame_values)
        return (_in_units(cfg, [("drum.png", drum_figure)])
                + [("segregation.png", lambda m, path: segregation_figure(history, path)),
                   ("drum.gif", animation)])

    def final_outputs(self, model):
        return []

    def summary_lines(self, cfg):
        d = cfg["drum"]
        return [f"  drum: R = {d['radius']:g} d, fill {d['fill']:g}, omega = {d['omega']:g} "
                f"gamma, n = {d['n'] if d['n'] is not None else 'default'}, initial phi1 = "
                f"{d['initial']:g}"]

    def metric_lines(self, m):
        mb = m["mass_balance"]
        return [f"  mass balance: relative residual "
                f"{_fmt(mb['species1']['relative_residual'], 2)} (species 1), "
                f"{_fmt(mb['species2']['relative_residual'], 2)} (species 2)",
                f"  {_fmt(m['rotations'])} rotations; segregation index "
                f"{_fmt(m['segregation_index'])}; core minus rim phi1 "
                f"{_fmt(m['core_minus_rim'])}"]

    def done_text(self, result):
        return (f"{_g(result['rotations'])} rotations, segregation index "
                f"{_g(result['segregation_index'], '.3f')}, core minus rim phi1 "
                f"{_g(result['core_minus_rim'], '.3f')}")


class CylinderKind(_VTKKind):
    """What a configured run needs of the cylindrical silo (:mod:`fipy_granular.kinds`).

    config section ``[cylinder]``.
    """

    name = "cylinder"

    @property
    def metric_kinds(self):
        from .cylinder import METRIC_KINDS
        return METRIC_KINDS

    def build(self, cfg):
        from .cylinder import build
        return build(cfg)

    def state_spec(self, cfg):
        from .cylinder import CylindricalSilo, _section_size
        fake = CylindricalSilo.__new__(CylindricalSilo)
        fake.nr = cfg["cylinder"]["nr"]
        fake.nz = _section_size(cfg)[1]
        return CylindricalSilo.state_spec(fake)

    def until(self, cfg):
        from .cylinder import plan
        return plan(cfg)["duration"] / cfg["mixture"]["gamma"]

    def datasets(self, model):
        from .io.vtk_cylinder import datasets
        return datasets(model)

    def frame_value(self, model):
        from .cylinder import mean_height
        return mean_height(model)

    def start_value(self, model):
        return self.frame_value(model)

    def progress_text(self, model, start):
        from .cylinder import mean_height
        d = model.mixture.grain_size
        return f"mean rise {(mean_height(model) - start) / d:.1f} d"

    def metrics(self, model, frame_values, config_hash):
        from .cylinder import metrics
        return metrics(model, frame_values, config_hash=config_hash)

    def pictures(self, model, frame_values=(), cfg=None):
        from .plotting_cylinder import deposit_figure, radial_profiles_figure
        return _in_units(cfg, [("deposit.png", deposit_figure),
                               ("profiles.png", radial_profiles_figure)])

    def final_outputs(self, model):
        from .io.vtk_cylinder import write_3d
        return [("silo3d.vtu", write_3d)]

    def summary_lines(self, cfg):
        from .cylinder import _section_size, plan
        c = cfg["cylinder"]
        q = plan(cfg)["feed"]
        return [f"  cylinder: r_w = {c['radius']:g} d, spout r_s = {c['spout_radius']:g} d, "
                f"{c['nr']} x {_section_size(cfg)[1]} cells, geometry {c['geometry']!r}, "
                f"start {c['initial']!r}",
                f"  feed: Q1 = {q[0]:g}, Q2 = {q[1]:g} v d^2"]

    def metric_lines(self, m):
        mb, rise, seg = m["mass_balance"], m["rise_rate"], m["radial_segregation"]
        return [
            f"  mass balance: relative residual {_fmt(mb['species1']['relative_residual'], 2)} "
            f"(species 1), {_fmt(mb['species2']['relative_residual'], 2)} (species 2)",
            f"  rise rate: {_fmt(rise['measured'])} d per 1/gamma (expected "
            f"{_fmt(rise['expected'])})",
            f"  radial segregation at z = {_fmt(seg['z'])} d: phi1 {_fmt(seg['phi1_axis'])} "
            f"(axis side), {_fmt(seg['phi1_wall'])} (wall side), front at r = "
            f"{_fmt(seg['front_radius'])} d"]

    def done_text(self, result):
        seg = result["radial_segregation"]
        from .cylinder import LAYER_LINES
        pairs = ", ".join(str(result[f"layers_{round(100 * f)}"]["count"]) for f in LAYER_LINES)
        lines = " and ".join(f"{f:g}" for f in LAYER_LINES)
        swing = result[f"layers_{round(100 * LAYER_LINES[0])}"]["min_swing"]
        return (f"laid phi1 at z = {_g(seg['z'])} d: {_g(seg['phi1_axis'])} (axis side), "
                f"{_g(seg['phi1_wall'])} (wall side); layer pairs at {lines} r_w "
                f"(swing >= {swing:g}): {pairs}")


def _in_units(cfg, pictures):
    """``pictures`` (``[(name, draw)]``), each draw given ``units=`` the record of ``cfg``.

    Only a config with physical units (a ``[units]`` section giving the grain
    size) changes them; otherwise the draw functions come back as they are.
    """
    if not (isinstance(cfg, dict) and cfg.get("units")):
        return pictures
    from .units import has_units, record_of
    record = record_of(cfg)
    if not has_units(record):
        return pictures
    return [(name, functools.partial(draw, units=record)) for name, draw in pictures]


def _g(value, spec=".3g"):
    """A number of a closing line, or "n/a" where the run has none (a null metric)."""
    return "n/a" if value is None else format(value, spec)


def _feed_text(cfg):
    """The 2-D silo's feed in one line: its kind and the keys that kind uses (grain units)."""
    from .config import _FEED_KEYS, feed_schedule
    f = cfg["feed"]
    kind = f.get("kind", "constant")
    if kind == "constant":
        return f"feed: J1 = {f['J1']:g}, J2 = {f['J2']:g} v d"
    parts = []
    for key in _FEED_KEYS[kind]:
        value = f.get(key)
        if value is None:
            continue
        if isinstance(value, list):
            value = "[" + ", ".join(f"{v:g}" for v in value) + "]"
        elif isinstance(value, float):
            value = f"{value:g}"
        parts.append(f"{key} = {value}")
    mean = sum(feed_schedule(cfg).mean())
    over = "a period" if kind != "table" or f.get("repeat") else "the table's rows"
    return (f"feed: {kind}, {', '.join(parts)} (v d and 1/gamma); mean J1 + J2 over {over} "
            f"= {mean:.4g} v d")


def _clean(value):
    """Non-finite numbers as None (JSON null), numpy scalars as Python numbers."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _fmt(value, digits=3):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "none"
    return f"{value:.{digits}g}"


#: the kinds of model a config can name, by section
KINDS = {"silo": Kind(), "cylinder": CylinderKind(), "drum": DrumKind()}


def kind_of(cfg):
    """The :class:`Kind` of a resolved config (the geometry section it holds)."""
    for name, kind in KINDS.items():
        if name != "silo" and name in cfg:
            return kind
    return KINDS["silo"]

