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

    def pictures(self, model):
        """``[(file name, draw(model, path))]`` written at the end when ``run.pictures``."""
        from .plotting import deposit_figure, profiles_figure
        return [("deposit.png", deposit_figure), ("profiles.png", profiles_figure)]

    def final_outputs(self, model):
        """``[(file name, write(model, path))]`` written at the end with the series."""
        return []

    def summary_lines(self, cfg):
        """Lines of ``fipy-granular info`` about the geometry."""
        s = cfg["silo"]
        return [f"  silo: L = {s['length']:g} d, {s['nx']} x {s['ny']} cells, geometry "
                f"{s['geometry']!r}, start {s['initial']!r}",
                f"  feed: J1 = {cfg['feed']['J1']:g}, J2 = {cfg['feed']['J2']:g} v d"]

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


def _fmt(value, digits=3):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "none"
    return f"{value:.{digits}g}"


#: the kinds of model a config can name, by section
KINDS = {"silo": Kind()}


def kind_of(cfg):
    """The :class:`Kind` of a resolved config (the geometry section it holds)."""
    for name, kind in KINDS.items():
        if name != "silo" and name in cfg:
            return kind
    return KINDS["silo"]
