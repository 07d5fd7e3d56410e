"""The 2-D silo (the paper's granular Hele-Shaw cell) as a geometry of configured runs."""

import math

import numpy as np

from ...config.flow import cell_state_names
from ...numerics.state import column_state_spec
from ..base import (RISE_SHORT, Geometry, coordinate_scale, flow_lines, fmt, in_units,
                    mass_balance_line, row_budget_notes)
from . import schema

__all__ = ["GEOMETRY", "SiloGeometry"]


#: grain sizes of shortfall that pass without a note: the heap the rise is measured over is
#: the mean repose angle's line, a grain or two off the real heap's (at rise 0.5 d the
#: default fill ends 0.09 d over it)
RISE_SLACK = 2.0
#: grain sizes of deposit at the wall below which the heap never reached it
WALL_REACHED = 1.0


class SiloGeometry(Geometry):
    """The 2-D silo: config section ``[silo]`` (the default geometry)."""

    name = "silo"
    schema_module = schema
    path_keys = ("silo.geometry",)
    summary_columns = ("layers.count", "layers.wavelength", "layers.swing",
                       "segregation_front.width", "segregation_front.phi_wall",
                       "segregation_front.phi_pour")
    memory_keys = ("silo.nx", "silo.ny")
    physical_summary = ("layers.wavelength", "segregation_front", "rise_rate", "t")
    optional_sections = schema.OPTIONAL

    # ---------------------------------------------------------------- configs
    def until(self, cfg):
        return schema.plan(cfg)["duration"] / cfg["mixture"]["gamma"]

    def state_spec(self, cfg):
        return column_state_spec(cfg["silo"]["nx"], cfg["silo"]["ny"], cell_state_names(cfg))

    def surface_cells(self, cfg):
        return cfg["silo"]["nx"]

    def cost_sample(self, cfg):
        """A piece at most 2000 cells wide (the cost per cell and step is flat in nx)."""
        import copy
        from ...config.api import resolve
        s = cfg["silo"]
        nx = min(s["nx"], 2000)
        small = copy.deepcopy(cfg)
        # the same cells per grain where it can (the cost per cell and step does not depend on
        # it): a piece narrower than a grain is taken a grain wide
        small["silo"].update(nx=nx, length=max(s["length"] * nx / s["nx"], 1.0), height=None,
                             ny=None)
        return resolve(small)

    def dry_run_head(self, cfg, est):
        s = cfg["silo"]
        return (f"cells: {s['nx']} along the slope, deposit {s['nx']} x {s['ny']} = "
                f"{s['nx'] * s['ny']:,}")

    # ---------------------------------------------------------------- a run
    def frame_writers(self, out, frames, cfg, interrupt=None):
        """The silo honours ``run.output`` ("vtk" or "xdmf"), ``run.precision``, ``run.fields``
        and ``run.coordinates`` (:func:`~fipy_granular.geometries.base.coordinate_scale`);
        ``interrupt`` as :func:`.output.frame_writers`."""
        from .output import frame_writers
        return frame_writers(out, frames, cfg["run"], coordinate_scale(cfg), interrupt)

    def frame_value(self, model):
        """The mean surface height (its slope over the last quarter is the rise rate)."""
        return float(np.mean(model.h))

    def progress_text(self, model, start):
        d = model.mixture.grain_size
        return f"mean surface {(float(np.mean(model.h)) - start) / d:.1f} d above the start"

    def metrics(self, model, frame_values, config_hash):
        from .measure import run_metrics
        return run_metrics(model, frame_values, config_hash=config_hash)

    @property
    def metric_kinds(self):
        from .measure import METRIC_KINDS
        return METRIC_KINDS

    def pictures(self, model, frame_values=(), cfg=None):
        from .plotting import deposit_figure, profiles_figure
        return in_units(cfg, [("deposit.png", deposit_figure),
                              ("profiles.png", profiles_figure)])

    def notes(self, cfg):
        """The flow notes, and a thin law asked to carry a feed far past the thin-flow
        picture (issue 18)."""
        from ...physics.flow import thin_law_note
        s = cfg["silo"]
        notes = super().notes(cfg) + row_budget_notes("silo.ny", s["ny"], s["height"], s["nx"])
        dy = s["height"] / s["ny"]
        if s.get("surface_renewal") == "stacked" and dy > s["surface_layer"] / 2:
            notes.append(f"silo.surface_renewal = 'stacked' reads the rows: rows of {dy:.3g} d, "
                         f"over half the surface layer ({s['surface_layer']:g} d), deepen its "
                         "memory (the wavelength grows by 3% at rows of d, 11% at 2 d; "
                         "docs/model.md, section 6.11); a larger silo.ny keeps it to the layer")
        if (cfg.get("flow") or {}).get("law", "thin") != "thin":
            return notes
        peak = schema.feed_schedule(cfg).max_rate()
        note = thin_law_note(peak, "the pour point")  # R = J / v (grain units: v = 1)
        return notes + ([] if note is None else [note])

    def coarser_hint(self, cfg):
        """Cells of d across, where the default d/2 is in use (README, "The grid follows the
        width": 4.6-5.3 times faster at 375 and 1000 d, the wavelength 2.8% longer)."""
        from ...numerics.state import default_cells
        s = cfg["silo"]
        if s["nx"] != default_cells(s["length"]):
            return None
        return (f"silo.nx = {max(3, math.ceil(round(s['length'], 9)))} (cells of d, not d/2) "
                "steps about "
                "5 times faster (4.6-5.3 measured at 375 and 1000 d) for a layer wavelength "
                "2.8% longer (README, 'The grid follows the width')")

    def result_notes(self, cfg, model, result, start):
        """A fill asked to rise ``run.rise`` whose surface rose less than half of it (the
        mean surface over the heap resting on the wall, as the rise is asked), or whose
        deposit never reached the wall: most of the feed still rolls (a feed far past the
        thin-flow picture, a cap without stopping)."""
        r, L = cfg["run"], cfg["silo"]["length"]
        if r["duration"] is not None:
            return []
        d = model.mixture.grain_size
        rose = (float(np.mean(model.h)) - start) / d - schema.plan(cfg)["area_to_heap"] / L
        wall = float(model.h[0] - model.deposit.floor[0]) / d
        mb = result["mass_balance"].values()
        rolling, poured = sum(sp["rolling"] for sp in mb), sum(sp["poured"] for sp in mb)
        short = not (rose >= RISE_SHORT * r["rise"] or r["rise"] - rose <= RISE_SLACK)
        reached = wall >= min(WALL_REACHED, RISE_SHORT * r["rise"])
        if not short and reached:
            return []
        where = (f"the mean surface ends {rose:.3g} d over the heap resting on the wall"
                 if rose >= 0 else
                 f"the mean surface ends {-rose:.3g} d below the heap resting on the wall")
        said = [f"{where}, less than {RISE_SHORT:.0%} of the rise asked"] if short else []
        if not reached:
            said.append(f"the heap never reached the wall (the deposit there is {wall:.2g} d "
                        "thick)")
        return [f"run.rise = {r['rise']:g} d: {'; '.join(said)}; "
                f"{100 * rolling / max(poured, 1e-300):.3g}% of the poured grains still roll "
                "at the end"]

    # ---------------------------------------------------------------- reports
    def summary_lines(self, cfg):
        s = cfg["silo"]
        return [f"  silo: L = {s['length']:g} d, {s['nx']} x {s['ny']} cells, geometry "
                f"{s['geometry']!r}, start {s['initial']!r}", "  " + _feed_text(cfg)] + \
            flow_lines(cfg)

    def metric_lines(self, m):
        lay, front, rise = m["layers"], m["segregation_front"], m["rise_rate"]
        return [
            mass_balance_line(m),
            f"  rise rate: {fmt(rise['measured'])} d per 1/gamma (expected "
            f"{fmt(rise['expected'])})",
            f"  segregation front: width {fmt(front['width'])} d at height {fmt(front['y'])} d",
            f"  layers at x = {fmt(lay['x'])} d: {lay['count']} pairs, "
            + (f"wavelength {fmt(lay['wavelength'])} d" if fmt(lay["wavelength"]) != "none"
               else "no wavelength measured (it needs two layer pairs or more)")]

    def done_text(self, result):
        lay = result["layers"]
        return (f"layer pairs at x = {lay['x']:g} d, heights {lay['y_from']:.3g}-"
                f"{lay['y_to']:.3g} d (swing >= {lay['min_swing']:g}): {lay['count']}")

    def regime(self, metrics, cfg):
        from .measure import classify_regime
        return classify_regime(metrics, length=None if cfg is None else cfg["silo"]["length"])


def _feed_text(cfg):
    """The feed in one line: its kind and the keys that kind uses (grain units)."""
    f = cfg["feed"]
    kind = f.get("kind", "constant")
    if kind == "constant":
        return f"feed: J1 = {f['J1']:g}, J2 = {f['J2']:g} v d"
    parts = []
    for key in schema.FEED_KEYS[kind]:
        value = f.get(key)
        if value is None:
            continue
        if isinstance(value, list):
            value = "[" + ", ".join(f"{v:g}" for v in value) + "]"
        elif isinstance(value, float):
            value = f"{value:g}"
        parts.append(f"{key} = {value}")
    mean = sum(schema.feed_schedule(cfg).mean())
    over = "a period" if kind != "table" or f.get("repeat") else "the table's rows"
    return (f"feed: {kind}, {', '.join(parts)} (v d and 1/gamma); mean J1 + J2 over {over} "
            f"= {mean:.4g} v d")


GEOMETRY = SiloGeometry()
