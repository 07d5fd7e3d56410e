"""The cylindrical silo filled from a central spout as a geometry of configured runs."""

import math

from ...config.flow import cell_state_names
from ...numerics.state import column_state_spec
from ..base import (RISE_SHORT, Geometry, coordinate_scale, flow_lines, fmt, in_units,
                    mass_balance_line, num, row_budget_notes)
from . import schema

__all__ = ["GEOMETRY", "CylinderGeometry"]


class CylinderGeometry(Geometry):
    """The cylindrical silo: config section ``[cylinder]``."""

    name = "cylinder"
    schema_module = schema
    path_keys = ("cylinder.geometry",)
    summary_columns = ("radial_segregation.phi1_axis", "radial_segregation.phi1_wall",
                       "radial_segregation.front_radius")
    cells_word = "rings"
    memory_keys = ("cylinder.nr", "cylinder.nz")
    optional_sections = schema.OPTIONAL

    def until(self, cfg):
        return schema.plan(cfg)["duration"] / cfg["mixture"]["gamma"]

    def state_spec(self, cfg):
        return column_state_spec(cfg["cylinder"]["nr"], schema.section_size(cfg)[1],
                                 cell_state_names(cfg))

    def surface_cells(self, cfg):
        return cfg["cylinder"]["nr"]

    @property
    def metric_kinds(self):
        from .measure import METRIC_KINDS
        return METRIC_KINDS

    def frame_value(self, model):
        """The area-weighted mean surface height."""
        from .measure import mean_height
        return mean_height(model)

    def progress_text(self, model, start):
        d = model.mixture.grain_size
        return f"mean surface {(self.frame_value(model) - start) / d:.1f} d above the start"

    def metrics(self, model, frame_values, config_hash):
        from .measure import metrics
        return metrics(model, frame_values, config_hash=config_hash)

    def pictures(self, model, frame_values=(), cfg=None):
        from .plotting import deposit_figure, radial_profiles_figure
        return in_units(cfg, [("deposit.png", deposit_figure),
                              ("profiles.png", radial_profiles_figure)])

    def build(self, cfg):
        """The model and plan of :func:`.schema.build`; the model keeps the factor of its
        3-D view's points (``run.coordinates``, :func:`~..base.coordinate_scale`)."""
        model, plan = schema.build(cfg)
        model.view3d_scale = coordinate_scale(cfg)  # final_outputs reads it
        return model, plan

    def final_outputs(self, model, cfg=None):
        """``silo3d.vtu`` (bounded, :data:`~.output.VIEW3D_CELLS`) unless ``run.view3d`` is
        false (the config's, else the one :func:`~.schema.build` set on the model); its
        points in metres with ``run.coordinates = "physical"``."""
        import functools
        from .output import write_3d
        on = getattr(model, "view3d", True) if cfg is None else cfg["run"].get("view3d", True)
        scale = getattr(model, "view3d_scale", 1.0) if cfg is None else coordinate_scale(cfg)
        write = write_3d if scale == 1.0 else functools.partial(write_3d, scale=scale)
        return [("silo3d.vtu", write)] if on else []

    def notes(self, cfg):
        """The flow notes, and a thin law whose rolling layer at the spout's rim,
        ``(Q1 + Q2) / (2 pi r_s v)``, is far past the thin-flow picture."""
        import math
        from ...physics.flow import thin_law_note
        c, f = cfg["cylinder"], cfg["feed"]
        height, nz = schema.section_size(cfg)
        notes = super().notes(cfg) + row_budget_notes("cylinder.nz", nz, height, c["nr"])
        if (cfg.get("flow") or {}).get("law", "thin") != "thin":
            return notes
        note = thin_law_note((f["Q1"] + f["Q2"]) / (2 * math.pi * c["spout_radius"]),
                             "the spout's rim")
        return notes + ([] if note is None else [note])

    def summary_lines(self, cfg):
        c = cfg["cylinder"]
        q = schema.plan(cfg)["feed"]
        return [f"  cylinder: r_w = {c['radius']:g} d, spout r_s = {c['spout_radius']:g} d, "
                f"{c['nr']} x {schema.section_size(cfg)[1]} cells, geometry "
                f"{c['geometry']!r}, start {c['initial']!r}",
                f"  feed: Q1 = {q[0]:g}, Q2 = {q[1]:g} v d^2"] + flow_lines(cfg)

    def metric_lines(self, m):
        rise, seg = m["rise_rate"], m["radial_segregation"]
        measured = ("not measured (too few frames)" if rise["measured"] is None
                    else f"{fmt(rise['measured'])} d per 1/gamma")
        return [
            mass_balance_line(m),
            f"  rise rate: {measured} (expected {fmt(rise['expected'])} d per 1/gamma)",
            f"  radial segregation at z = {fmt(seg['z'])} d: phi1 {fmt(seg['phi1_axis'])} "
            f"(axis side), {fmt(seg['phi1_wall'])} (wall side), front at r = "
            f"{fmt(seg['front_radius'])} d"]

    def result_notes(self, cfg, model, result, start):
        """A fill asked to rise ``run.rise`` that ends with more than half of what it
        poured still rolling (a feed far past the thin flows: the rolling layer at the spout
        is ``(Q1 + Q2) / (2 pi r_s v)``): noted, as the 2-D silo's short rise is."""
        if cfg["run"]["duration"] is not None:
            return []
        mb = result["mass_balance"].values()
        rolling, poured = sum(sp["rolling"] for sp in mb), sum(sp["poured"] for sp in mb)
        if not rolling > RISE_SHORT * poured:
            return []
        c, f = cfg["cylinder"], cfg["feed"]
        layer = (f["Q1"] + f["Q2"]) / (2 * math.pi * c["spout_radius"])
        return [f"run.rise = {cfg['run']['rise']:g} d: {100 * rolling / poured:.3g}% of the "
                f"poured grains still roll at the end; the feed makes a rolling layer of about "
                f"{layer:.3g} d at the spout, far past the thin flows (README, 'Flow laws')"]

    def done_text(self, result):
        from .measure import LAYER_LINES
        seg = result["radial_segregation"]
        pairs = ", ".join(num(result[f"layers_{round(100 * f)}"]["count"], "d")
                          for f in LAYER_LINES)
        lines = " and ".join(f"{f:g}" for f in LAYER_LINES)
        swing = result[f"layers_{round(100 * LAYER_LINES[0])}"]["min_swing"]
        return (f"laid phi1 at z = {num(seg['z'])} d: {num(seg['phi1_axis'])} (axis side), "
                f"{num(seg['phi1_wall'])} (wall side); layer pairs at {lines} r_w "
                f"(swing >= {swing:g}): {pairs}")


GEOMETRY = CylinderGeometry()
