"""The thin rotating drum as a geometry of configured runs."""

from ..base import Geometry, flow_lines, fmt, in_units, mass_balance_line, num
from . import schema

__all__ = ["GEOMETRY", "DrumGeometry"]


class DrumGeometry(Geometry):
    """The rotating drum: config section ``[drum]``."""

    name = "drum"
    schema_module = schema
    summary_columns = ("segregation_index", "core_minus_rim")
    memory_keys = ("drum.n", "drum.radius")
    optional_sections = schema.OPTIONAL
    stepping_defaults = {"fast_uphill": schema.STEPPING["fast_uphill"]}

    @property
    def metric_kinds(self):
        from .measure import METRIC_KINDS
        return METRIC_KINDS

    def until(self, cfg):
        return schema.duration(cfg) / cfg["mixture"]["gamma"]

    def state_spec(self, cfg):
        return self.build(cfg)[0].state_spec()  # the bed grid is small: build it

    def surface_cells(self, cfg):
        return schema.sizes(cfg)["n"]

    def frame_value(self, model):
        """The segregation index (recorded at each frame: its history)."""
        return float(model.segregation_index())

    def progress_text(self, model, start):
        return f"{model.rotations:.2f} rotations, segregation index {model.segregation_index():.3f}"

    @staticmethod
    def _history(model, frame_values):
        return [(t / model.period, v) for t, v in frame_values]

    def metrics(self, model, frame_values, config_hash):
        from .measure import metrics
        out = metrics(model, self._history(model, frame_values))
        out["config_hash"] = config_hash
        from ..base import clean
        return clean(out)

    def pictures(self, model, frame_values=(), cfg=None):
        from .plotting import animation, drum_figure, segregation_figure
        history = self._history(model, frame_values)
        return (in_units(cfg, [("drum.png", drum_figure)])
                + [("segregation.png", lambda m, path: segregation_figure(history, path)),
                   ("drum.gif", animation)])

    def summary_lines(self, cfg):
        d = cfg["drum"]
        return [f"  drum: R = {d['radius']:g} d, fill {d['fill']:g}, omega = {d['omega']:g} "
                f"gamma, n = {d['n'] if d['n'] is not None else 'default'}, initial phi1 = "
                f"{d['initial']:g}"] + flow_lines(cfg)

    def metric_lines(self, m):
        return [mass_balance_line(m),
                f"  {fmt(m['rotations'])} rotations; segregation index "
                f"{fmt(m['segregation_index'])}; core minus rim phi1 "
                f"{fmt(m['core_minus_rim'])}"]

    def done_text(self, result):
        return (f"{num(result['rotations'])} rotations, segregation index "
                f"{num(result['segregation_index'], '.3f')}, core minus rim phi1 "
                f"{num(result['core_minus_rim'], '.3f')}")


GEOMETRY = DrumGeometry()
