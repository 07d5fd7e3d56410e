"""A fill, then its discharge, in one config and one run (docs/model.md, section 5.4).

A fill's config with a ``[discharge]`` section that names no ``fill``
(:func:`~.schema.is_combined`) runs the fill to its end, then discharges
what it laid, on one controller: one clock (the discharge starts at the
fill's end), one progress, one checkpoint, one Ctrl-C.  The fill is the
registry's 2-D silo (asked by name, :data:`FILL_KIND`, never imported); the
config's sections are the fill's, its ``[run]`` the fill's (frames, vtk,
pictures and checkpoints for the whole run), and its ``[discharge]`` the
discharge's keys with the discharge's ``fraction`` and ``cfl``
(:data:`~.schema.FOLLOWING`).  The frames (:func:`frame_times`) are the fill
alone's (``run.frames`` equal parts of the fill, one at its end, where the
run is still the fill's), then ``run.frames`` equal parts of the discharge:
the fill steps as it does alone, to the bit.

:class:`FillThenDischarge` holds the fill's model and, from the fill's end
on, the discharge's, built from the fill's final state
(:func:`~.fill.fill_of_model`, as a discharge of a finished fill's directory
is).  Its checkpoint holds both states (``fill_*``, ``dis_*``, and
``phase``, ``t``, ``steps`` of the run): the fill's final state stays in it after the switch, so a
resume rebuilds the discharge from it and restores the discharge's state
onto it, bit for bit.
"""

import numpy as np

from ...errors import CheckpointError

__all__ = ["FILL_KIND", "FillThenDischarge", "fill_config", "combined_schema", "state_spec",
           "plan_fill", "frame_times", "discharge_sample"]

#: the geometry whose fill a config with a following [discharge] runs
FILL_KIND = "silo"
_FILL, _DIS = "fill_", "dis_"
_planned = {}


def fill_config(cfg):
    """The fill's part of a combined config: its sections but ``[discharge]`` (shared dicts)."""
    return {k: v for k, v in cfg.items() if k != "discharge"}


def combined_schema():
    """The schema of a fill's config with a following ``[discharge]``."""
    from .. import geometry
    from .schema import FOLLOWING
    out = dict(geometry(FILL_KIND).schema)
    out["discharge"] = FOLLOWING
    return out


def plan_fill(cfg):
    """``(fill geometry, fill config, fill's end (model units), planned Fill)`` of a resolved
    combined config (cached by the fill's config hash)."""
    from ...config.api import config_hash
    from .. import geometry
    from .fill import fill_of_model
    fcfg = fill_config(cfg)
    key = config_hash(fcfg)
    hit = _planned.get(key)
    if hit is None:
        geo = geometry(FILL_KIND)
        model, plan = geo.build(fcfg)
        fill = fill_of_model(model, fcfg, "[discharge]", planned=True)
        hit = (geo, plan["until"], fill)
        _planned.clear()
        _planned[key] = hit
    geo, until, fill = hit
    return geo, fcfg, until, fill


def state_spec(cfg):
    """The checkpoint spec of a combined run: the fill's and the discharge's, and the phase."""
    from .model import state_spec as discharge_spec
    from .schema import RECORDS
    geo, fcfg, _, fill = plan_fill(cfg)
    out = {_FILL + k: v for k, v in geo.state_spec(fcfg).items()}
    out.update({_DIS + k: v for k, v in discharge_spec(fill.nx, fill.ny, RECORDS).items()})
    out["phase"] = ((), "i", 0, 1)
    out["t"] = ((), "f", 0.0, None)  # the run's clock and steps (the job's books read them)
    out["steps"] = ((), "i", 0, None)
    return out


def frame_times(cfg, until):
    """The frame times of a combined run ending at ``until``: the fill's alone (its own
    frames, one at its end, so that it steps as the fill alone does), then ``run.frames``
    equal parts of the discharge after the fill's end."""
    from ...run.controller import frame_times as equal_parts
    geo, fcfg, t_fill, _ = plan_fill(cfg)
    return (geo.frame_times(fcfg, t_fill)
            + equal_parts(until, frames=cfg["run"]["frames"], start=t_fill)[1:])


def discharge_sample(cfg, max_cells=250_000, fill=None):
    """``(model, until)`` of a discharge like a combined run's, for timing its steps before
    the fill has run (the dry run; a tiny one compiles the kernels).

    On the fill's grid (a flat floor's with fewer rows when it has more than ``max_cells``
    cells), from a flat-topped bed of the volume the fill will pour (at most 95% of the
    room), half of each species, built as the run builds its discharge
    (:func:`~.schema.build`).  ``fill``: a finished fill's :class:`~.fill.Fill` instead
    of the combined config's planned one (the dry run of ``fipy-granular discharge``).
    """
    import copy
    from .schema import build
    planned = plan_fill(cfg)[3] if fill is None else fill
    fill = copy.copy(planned)
    if fill.flat:
        fill.ny = min(fill.ny, max(4, max_cells // fill.nx))
        fill.height = fill.ny * fill.dy
    rows = np.arange(fill.ny)[:, None]
    is_open = rows >= fill.floor_rows[None, :]
    cell = fill.dx * fill.dy
    share = min(planned.total_volume / (cell * is_open.sum()), 0.95)
    full = is_open & (rows < fill.floor_rows[None, :]
                      + np.round(share * is_open.sum(axis=0))[None, :])
    fill.volume1 = fill.volume2 = np.where(full, 0.5 * cell, 0.0)
    fill.total_volume = float(full.sum() * cell)
    model, plan = build(cfg, fill)
    return model, plan["until"]


class FillThenDischarge:
    """The fill's model until its end ``t_fill``, then the discharge's (one clock).

    Parameters
    ----------
    cfg : dict
        The resolved combined config.
    """

    def __init__(self, cfg):
        from .. import geometry
        self.cfg = cfg
        self.fill_geometry = geometry(FILL_KIND)
        self.fill_cfg = fill_config(cfg)
        self.fill, plan = self.fill_geometry.build(self.fill_cfg)
        self.t_fill = plan["until"]
        self.discharge = None
        self._wall = 0.0
        self._warm = False
        self._spec = state_spec(cfg)

    # ------------------------------------------------------------------ views
    @property
    def phase(self):
        """0 while filling, 1 once the discharge has begun."""
        return 0 if self.discharge is None else 1

    @property
    def current(self):
        """The model that steps now."""
        return self.fill if self.discharge is None else self.discharge

    @property
    def t(self):
        return self.current.t

    @property
    def cells(self):
        """Cells a step of the model that steps now updates."""
        return self.current.cells

    @property
    def steps(self):
        return self.fill.steps + (0 if self.discharge is None else self.discharge.steps)

    @property
    def wall_time(self):
        return self._wall + self.fill.wall_time + (
            0.0 if self.discharge is None else self.discharge.wall_time)

    @wall_time.setter
    def wall_time(self, value):
        self._wall = float(value) - (self.wall_time - self._wall)

    def frame_datasets(self):
        """The frame of the model that steps now (the fill's, then the discharge's)."""
        return self.current.frame_datasets()

    def __getattr__(self, name):  # the discharge's views (outlet_phi1, mass_balance ...)
        if name in ("discharge", "fill") or self.__dict__.get("discharge") is None:
            raise AttributeError(name)
        return getattr(self.__dict__["discharge"], name)

    # ---------------------------------------------------------------- stepping
    def _begin_discharge(self):
        from .fill import fill_of_model
        from .schema import build
        fill = fill_of_model(self.fill, self.fill_cfg, "[discharge]")
        self.discharge, _ = build(self.cfg, fill, start=self.t_fill)

    def advance(self, t_end, max_steps=2**62):
        """Step until ``t_end`` (or ``max_steps`` steps): the fill up to its end, the
        discharge after it; returns the steps taken."""
        t_end = float(t_end)
        taken = 0
        if max_steps == 0 and self.discharge is None and not self._warm:
            # compile (or load) the discharge's kernels now, on a tiny case: a run's timing
            # and the dry run's are of warm kernels
            discharge_sample(self.cfg, max_cells=64)[0].advance(0.0, max_steps=0)
            self._warm = True
        if self.discharge is None:
            taken = self.fill.advance(min(t_end, self.t_fill), max_steps)
            # the discharge begins once time goes on past the fill's end: at the fill's end
            # the run is still the fill's (its last frame, its metrics, as the fill alone)
            if self.fill.t >= self.t_fill and t_end > self.t_fill:
                self._begin_discharge()
        if self.discharge is not None and (taken < max_steps or max_steps == 0):
            if t_end > self.discharge.t or max_steps == 0:
                taken += self.discharge.advance(max(t_end, self.discharge.t),
                                                max(max_steps - taken, 0))
        return taken

    # ------------------------------------------------------------------ state
    def state_spec(self):
        return self._spec

    def state(self):
        """Both states (the discharge's a placeholder before it begins) and the phase."""
        out = {_FILL + k: v for k, v in self.fill.state().items()}
        if self.discharge is not None:
            dis = self.discharge.state()
        else:
            dis = {}
            for k, (shape, kind, lo, _) in self._spec.items():
                if k.startswith(_DIS):
                    dis[k[len(_DIS):]] = (np.zeros(shape, dtype=np.int64 if kind == "i" else
                                                   float) if shape else
                                          (int(lo or 0) if kind == "i" else 0.0))
        out.update({_DIS + k: v for k, v in dis.items()})
        out["phase"] = self.phase
        out["t"] = self.t
        out["steps"] = self.steps
        return out

    def restore(self, state):
        """Take a state from :meth:`state` (each part checked by its model)."""
        from ...errors import check_state
        check_state(state, self._spec)
        self.fill.restore({k[len(_FILL):]: v for k, v in state.items() if k.startswith(_FILL)})
        self.discharge = None
        if int(state["phase"]) == 1:
            if self.fill.t < self.t_fill:
                raise CheckpointError("checkpoint: a discharge begun before its fill's end")
            self._begin_discharge()
            self.discharge.restore({k[len(_DIS):]: v for k, v in state.items()
                                    if k.startswith(_DIS)})
        if float(state["t"]) != self.t or int(state["steps"]) != self.steps:
            raise CheckpointError("checkpoint: the run's time or step count disagrees with its "
                                  "parts'")

    def run(self, until=None, every=None, progress=None):
        """Fill, then discharge until ``until`` (default the end); returns self."""
        from ...run.drive import run_to
        return run_to(self, self.end if until is None else until, every, None, progress)

    @property
    def end(self):
        """The run's end: the discharge's (planned from the fill's config)."""
        from .schema import plan
        _, _, _, fill = plan_fill(self.cfg)
        return self.t_fill + plan(self.cfg, fill)["until"] / fill.gamma
