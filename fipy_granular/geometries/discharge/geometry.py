"""The discharge of a finished 2-D fill through an outlet in its floor, as a configured run."""

import math

from ...errors import ConfigError, quote
from ..base import Geometry, fmt, in_units, mass_balance_line, num
from . import schema
from .schema import is_combined

__all__ = ["GEOMETRY", "DischargeGeometry"]


class DischargeGeometry(Geometry):
    """A silo emptying: config section ``[discharge]`` (docs/model.md, section 5.4)."""

    name = "discharge"
    schema = schema.SCHEMA
    path_keys = ("discharge.fill",)
    summary_columns = ("outlet.cv", "outlet.fraction_within_10pc")
    physical_summary = ("t", "outlet")

    #: a fill's config with a following [discharge] may leave out the fill's [flow]
    optional_sections = ("flow",)

    def schema_for(self, raw):
        """A fill's config with a following ``[discharge]`` (no ``fill`` named) has the fill's
        sections besides (:func:`.sequence.combined_schema`)."""
        if is_combined(raw):
            from .sequence import combined_schema
            return combined_schema()
        return self.schema

    def accompanies(self, raw):
        from .sequence import FILL_KIND
        if is_combined(raw):
            return (FILL_KIND,)
        if isinstance(raw, dict) and FILL_KIND in raw:  # [silo] and a [discharge] naming a fill
            raise ConfigError(f"discharge.fill = {quote(raw['discharge']['fill'])}: beside "
                              f"[{FILL_KIND}], a [discharge] empties this config's own fill; "
                              "leave fill out, or discharge a finished fill from a config "
                              "without [silo]")
        return ()

    def _fill_geo(self):
        from .. import geometry
        from .sequence import FILL_KIND
        return geometry(FILL_KIND)

    def _fill(self, cfg, base_dir=None):
        from .fill import FILL_KEY, read_fill
        if is_combined(cfg):
            from .sequence import plan_fill
            return plan_fill(cfg)[3]
        value = cfg["discharge"]["fill"]
        if value is None:
            raise ConfigError(f"{FILL_KEY}: missing (the output directory of a finished fill)")
        return read_fill(value, base_dir, state=cfg["discharge"]["fill_state"])

    # ---------------------------------------------------------------- configs
    def resolve(self, cfg, base_dir=None):
        if is_combined(cfg):  # the fill's sections first, by the fill's geometry
            from .sequence import fill_config
            fcfg = fill_config(cfg)
            self._fill_geo().resolve(fcfg, base_dir)
            cfg.update(fcfg)
            schema.resolve(cfg, self._fill(cfg))
            _check_renewal(cfg, fcfg)
            return
        fill = self._fill(cfg, base_dir)
        cfg["discharge"]["fill"] = str(fill.path)
        schema.resolve(cfg, fill)
        _check_renewal(cfg, fill.cfg)

    example = False  # it needs a finished fill

    def check_units(self, cfg):
        """A discharge's ``[units]`` grain size must be its fill's (ConfigError, one line)."""
        if is_combined(cfg) or not cfg.get("units"):
            return
        from ...config.units import has_units, record_of
        fill = self._fill(cfg)
        mine = record_of(cfg)
        if getattr(fill, "axisymmetric", False) and cfg["discharge"]["rate"] is not None \
                and has_units(mine):
            raise ConfigError(f"discharge.rate = {quote(cfg['discharge']['rate'])}: a "
                              "cylinder's rate is a volume per time, in grain units (v d^2) "
                              "only; leave [units] out or let Beverloo's law give it")
        theirs = record_of(fill.cfg) if fill.cfg.get("units") else None
        if not (has_units(mine) and theirs is not None and has_units(theirs)):
            return
        a, b = mine["grain_size"], theirs["grain_size"]
        if abs(a - b) > 1e-9 * max(a, b):
            raise ConfigError(f"units.grain_size = {quote(f'{a * 1e3:.6g} mm')}: the fill's "
                              f"grain size is {b * 1e3:.6g} mm (its [units]); a discharge "
                              "takes its fill's grains: give the fill's grain size")

    def check_inputs(self, cfg):
        """What a dry run refuses as the run does (:meth:`check_units`)."""
        self.check_units(cfg)

    def check_output(self, cfg, out):
        """A discharge never writes into its fill's directory (nor replaces it); its
        ``[units]`` are its fill's (:meth:`check_units`)."""
        self.check_units(cfg)
        if is_combined(cfg):
            return
        import os
        from pathlib import Path
        fill = Path(os.path.realpath(cfg["discharge"]["fill"]))
        target = Path(os.path.realpath(os.fspath(out)))
        if target == fill or fill in target.parents:
            raise ConfigError(f"output = {quote(str(out))}: inside the fill's directory "
                              f"{quote(str(fill))}; a discharge never writes there: give "
                              "another output")

    def estimate(self, cfg):
        est = schema.estimate(cfg, self._fill(cfg))
        if is_combined(cfg):  # the fill's, then the discharge's
            from .sequence import fill_config
            first = self._fill_geo().estimate(fill_config(cfg))
            for k in ("steps", "disk_bytes", "checkpoint_bytes"):
                est[k] = est[k] + first[k]
            est["memory_bytes"] = est["memory_bytes"] + first["memory_bytes"]
            est["frames"] = 2 * cfg["run"]["frames"]  # the fill's, then the discharge's
        return est

    def build(self, cfg):
        if is_combined(cfg):
            from .sequence import FillThenDischarge
            model = FillThenDischarge(cfg)
            fill = self._fill(cfg)
            return model, dict(until=model.end, grain_size=fill.grain_size, gamma=fill.gamma)
        self.check_units(cfg)
        return schema.build(cfg, self._fill(cfg))

    def until(self, cfg):
        t = schema.plan(cfg, self._fill(cfg))["until"] / cfg["mixture"]["gamma"]
        if is_combined(cfg):
            from .sequence import plan_fill
            t = plan_fill(cfg)[2] + t
        return t

    def state_spec(self, cfg):
        if is_combined(cfg):
            from .sequence import state_spec
            return state_spec(cfg)
        from .model import state_spec
        fill = self._fill(cfg)
        return state_spec(fill.nx, fill.ny, schema.RECORDS)

    def surface_cells(self, cfg):
        fill = self._fill(cfg)
        return fill.nx * fill.ny

    def timed_parts(self, cfg, est):
        """A fill followed by its discharge is timed in two parts, each on its own sample
        with its kernels compiled first: the fill's (its geometry's) and the discharge's
        (:func:`.sequence.discharge_sample`, of the deposit's cells).  A discharge of a
        finished fill is timed on the same sample of its fill (at most 250,000 cells: the
        whole deposit is not built for a dry run)."""
        from .sequence import discharge_sample, fill_config
        if not is_combined(cfg):
            fill = self._fill(cfg)
            return [("", lambda: discharge_sample(cfg, fill=fill), fill.nx * fill.ny,
                     est["steps"])]
        fcfg, geo, fill = fill_config(cfg), self._fill_geo(), self._fill(cfg)
        first = geo.timed_parts(fcfg, geo.estimate(fcfg))
        steps = schema.estimate(cfg, fill)["steps"]
        return ([("the fill" + (f" ({label})" if label else ""), sample, n, k)
                 for label, sample, n, k in first]
                + [("the discharge", lambda: discharge_sample(cfg), fill.nx * fill.ny, steps)])

    def dry_run_head(self, cfg, est):
        fill = self._fill(cfg)
        return f"cells: deposit {fill.nx} x {fill.ny} = {fill.nx * fill.ny:,}, all moving"

    @property
    def metric_kinds(self):
        from .measure import METRIC_KINDS
        return METRIC_KINDS

    # ---------------------------------------------------------------- a run
    def start_outputs(self, cfg):
        """The discharge's own copy of its fill (:data:`.fill.SNAPSHOT`): its output directory
        stands alone, the fill's may be moved or deleted."""
        if is_combined(cfg):
            return []
        from .fill import SNAPSHOT, save_snapshot
        fill = self._fill(cfg)
        return [(SNAPSHOT, lambda path: save_snapshot(fill, path))]

    def frame_times(self, cfg, until):
        """A fill followed by its discharge: the fill's frames as the fill alone writes
        them, then the discharge's (:func:`.sequence.frame_times`)."""
        if is_combined(cfg):
            from .sequence import frame_times
            return frame_times(cfg, until)
        return super().frame_times(cfg, until)

    def frame_writers(self, out, frames, cfg, interrupt=None):
        """The ParaView series and ``outlet.csv`` (rewritten at each frame)."""
        from .output import save_outlet_csv
        series = super().frame_writers(out, frames, cfg, interrupt)
        if is_combined(cfg):  # the fill's frames, then the discharge's, in one series
            return series + [lambda m: save_outlet_csv(m.discharge, out / "outlet.csv")
                             if m.discharge is not None else None]
        return series + [lambda m: save_outlet_csv(m, out / "outlet.csv")]

    def frame_value(self, model):
        """The fraction of the fill discharged (the fill's own value while it fills)."""
        if getattr(model, "phase", 1) == 0:
            return model.fill_geometry.frame_value(model.fill)
        return model.discharged_fraction

    def start_value(self, model):
        if getattr(model, "phase", 1) == 0:
            return model.fill_geometry.start_value(model.fill)
        return self.frame_value(model)

    def progress_text(self, model, start):
        if getattr(model, "phase", 1) == 0:
            return "filling: " + model.fill_geometry.progress_text(model.fill, start)
        if hasattr(model, "phase"):
            return "discharging: " + self.progress_text(model.discharge, start)
        phi = model.outlet_phi1()
        return (f"discharged {100 * model.discharged_fraction:.1f}%, outlet phi1 "
                f"{'none' if math.isnan(phi) else format(phi, '.3f')}")

    def metrics(self, model, frame_values, config_hash):
        from .measure import metrics
        if not hasattr(model, "phase"):
            return metrics(model, config_hash=config_hash)
        out = metrics(model.discharge, config_hash=config_hash)
        # the job's steps and computing time: the fill's and the discharge's
        out["discharge_steps"] = out["steps"]
        out["steps"], out["wall_time_s"] = model.steps, model.wall_time
        out["units"]["steps"] = ("1 (count): steps of the job, the fill's (fill.steps) and the "
                                 "discharge's (discharge_steps)")
        out["units"]["discharge_steps"] = "1 (count): steps of the discharge"
        out["units"]["wall_time_s"] = "s: compute time of the job (the fill's and the discharge's)"
        filled = [(t, v) for t, v in frame_values if t <= model.t_fill]
        out["fill"] = model.fill_geometry.metrics(model.fill, filled, config_hash)
        out["fill"].pop("units", None)
        out["units"]["fill"] = "the fill's metrics (as a fill's metrics.json), at its end"
        return out

    def pictures(self, model, frame_values=(), cfg=None):
        from .output import write_outlet_csv
        from .plotting import discharge_figure
        if hasattr(model, "phase"):  # the fill's pictures of its end, then the discharge's
            filled = [(t, v) for t, v in frame_values if t <= model.t_fill]
            out = [(name, lambda m, path, draw=draw: draw(m.fill, path)) for name, draw in
                   model.fill_geometry.pictures(model.fill, filled, model.fill_cfg)]
            out += [(name, lambda m, path, draw=draw: draw(m.discharge, path)) for name, draw
                    in in_units(cfg, [("discharge.png", discharge_figure)])]
            if not cfg["run"]["vtk"]:
                out.append(("outlet.csv", lambda m, path: write_outlet_csv(m.discharge, path)))
            return out
        out = in_units(cfg, [("discharge.png", discharge_figure)])
        if cfg is not None and not cfg["run"]["vtk"]:
            out.append(("outlet.csv", write_outlet_csv))
        return out

    # ---------------------------------------------------------------- reports
    def summary_lines(self, cfg):
        c = cfg["discharge"]
        fill = self._fill(cfg)
        p = schema.plan(cfg, fill)
        ring = getattr(fill, "axisymmetric", False)
        vd, dd = ("v d^2", "d^3") if ring else ("v d", "d^2")
        rate = (f"Q = {p['rate']:.4g} {vd} (given)" if c["rate"] is not None else
                f"Q = {p['rate']:.4g} {vd} (Beverloo, C = {c['beverloo_c']:g}, "
                f"k = {c['beverloo_k']:g})")
        head = []
        if is_combined(cfg):
            from .sequence import fill_config
            head = self._fill_geo().summary_lines(fill_config(cfg))
        what = c.get("fill", "the fill above, at its end")
        return head + [
                f"  discharge of {what}: L = {p['length']:g} d, {fill.nx} x {fill.ny} "
                f"cells, {p['volume']:.4g} {dd} of grains",
                (f"  outlet: R_0 = {c['outlet_radius']:g} d on the axis, {rate}, "
                 if ring else
                 f"  outlet: D = {c['outlet_width']:g} d at x = {p['outlet_x']:g} d, {rate}, ")
                +
                f"B = {c['kinematic_b']:g} d, {p['flow']} flow",
                "  free surface: " + ("the fill's surface flow (segregating)"
                                      if c["surface_flow"] else
                                      "slides at the mean repose angle (no segregation)")]

    def metric_lines(self, m):
        o = m["outlet"]
        head = []
        if "fill" in m:
            head = ["  the fill:"] + self._fill_geo().metric_lines(m["fill"])[1:] + \
                ["  the discharge:"]
        return head + [mass_balance_line(m),
                f"  discharged {fmt(o['discharged_fraction'])} of the fill; outlet phi1: mean "
                f"{fmt(o['phi1_mean'])} (fill {fmt(o['phi1_fill'])}), CV {fmt(o['cv'])}",
                f"  within 10% of the fill's composition until {fmt(o['fraction_within_10pc'])}"
                f" of the fill had left; {m['flow']} flow",
                f"  outlet phi1 of the first fifth out {fmt(o['phi1_early'])}, of the last "
                f"{fmt(o['phi1_late'])}; surface "
                f"{'flow (segregating)' if m['surface_flow'] else 'slides (no segregation)'}"]

    def done_text(self, result):
        o = result["outlet"]
        both = (f"{result['fill']['steps']} of the fill, {result['discharge_steps']} of the "
                "discharge; " if "fill" in result and "discharge_steps" in result else "")
        return both + (f"{result['flow']} flow, discharged {num(o['discharged_fraction'])} of "
                       f"the fill; outlet phi1 CV {num(o['cv'])}, within 10% of the fill's mean "
                       f"until {_percent(o['fraction_within_10pc'])} of it had left")


def _percent(x):
    """A share as a percentage (``None`` when not measured)."""
    return "none" if x is None else f"{100 * x:.3g}%"


def _check_renewal(cfg, fill_cfg):
    """The discharge's surface flow renews the static surface as the ``"mixed"`` layer
    store only: a fill with ``silo.surface_renewal = "stacked"`` (docs/model.md, section
    6.11) is refused with the surface flow on (one line naming the key), not run with the
    other closure; its slides (``surface_flow = false``) do not use it."""
    renewal = (fill_cfg.get("silo") or {}).get("surface_renewal")
    if renewal == "stacked" and cfg["discharge"]["surface_flow"]:
        raise ConfigError(f"silo.surface_renewal = {quote(renewal)}: the discharge's surface "
                          "flow renews the surface layer as 'mixed' only; fill with 'mixed', "
                          "or discharge with surface_flow = false (--no-surface-flow)")


GEOMETRY = DischargeGeometry()
