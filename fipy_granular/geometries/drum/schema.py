"""The rotating drum's config: ``[drum]``, its ``[run]`` (rotations), resolve, estimate, build.

Lengths in grain sizes, the angular speed in units of gamma, times in
``1/gamma``; a run lasts ``run.rotations`` turns (or ``run.duration``).  The
optional ``[flow]`` section (:data:`fipy_granular.config.flow.FLOW`) selects the
flow law (docs/model.md, section 6.10, "The drum"); a config without it has the
paper's thin flow and the hash it always had.
"""

import math

from ...config.base import DURATION, SURFACE_LAYER, check_memory
from ...config.flow import (FLOW, cell_state_names, check_flow, check_step_limit,
                            flow_from_config)
from ...config.mixture import MIXTURE, mixture_from_config
from ...config.run import check_run, run_keys, whole_steps
from ...errors import ConfigError, ParameterError, quote
from ...numerics.stepping import DRUM_FAST_UPHILL, estimate_dt_drum, estimate_dt_drum_flow
from ...physics.flow import FlowLaw
from .sizes import (CELLS, FILL, INITIAL, OMEGA, OMEGA_UNITS, RADIUS, ROTATIONS, bed_sizes,
                    default_surface_cells)

__all__ = ["SCHEMA", "OPTIONAL", "STEPPING", "resolve", "estimate", "build", "duration",
           "sizes"]

#: the [drum] keys: key -> (type, default, unit and meaning[, unit kind])
DRUM = {
    "radius": (float, 50.0, "grain sizes: radius R of the disk, in (4, 1e4]", "length"),
    "fill": (float, 0.5, "area fraction of the disk holding grains, in [0.05, 0.95]"),
    "omega": (float, 0.002, "units of gamma: angular speed (counter-clockwise), in (0, 1]",
          "angular_speed"),
    "n": (int, None, "surface cells along the free surface (default 2 radius: cells of "
                     "about one grain); the bed's polar grid has n/2 rings"),
    "surface_layer": (float, None, "grain sizes: static surface layer the exchange sees "
                                   "(default 1)", "length"),
    "initial": (float, 0.5, "phi_1 of the bed at t = 0, in [0, 1]"),
}

#: the drum's stepping keys and their defaults; a config naming none of them resolves
#: without them (the reference stepping, and the hash a drum config always had)
STEPPING = {"stepping": "reference", "fast_cfl": 1.0, "fast_uphill": DRUM_FAST_UPHILL}

#: the drum's [run]: rotations, and the shared keys of the two steppings
RUN = {"rotations": (float, 5.0, "rotations of the drum to run (from t = 0), in (0, 1e5]"),
       **run_keys("duration", "frames", "vtk", "coordinates", "pictures",
                  "checkpoint_seconds", "cfl", "gamma_dt", "stepping", "fast_cfl",
                  "fast_uphill",
                  duration=(float, None, "1/gamma: simulated time to run (overrides "
                                         "rotations)", "time"),
                  cfl=(float, 0.2, "reference stepping: convection CFL number v dt/ds, in "
                                   "(0, 0.5]"),
                  gamma_dt=(float, 0.1, "reference stepping: largest gamma dt, in (0, 0.5]"),
                  stepping=(str, None, "'reference' (the default: the explicit scheme, cfl "
                                       "and gamma_dt) or 'fast' (the exchange integrated "
                                       "exactly over a step: fast_cfl and fast_uphill)"),
                  fast_cfl=(float, None, "fast stepping: outflow CFL number v n dt/ds, in "
                                         "(0, 1] (default 1)"),
                  fast_uphill=(float, None, "fast stepping: uphill CFL number gamma R "
                                            "cos^2(theta) dt/ds, in (0, 1] (default "
                                            f"{DRUM_FAST_UPHILL:g}, half the silo's)"))}

#: the sections of a drum config; ``[flow]`` (the flow law) is optional
SCHEMA = {"mixture": MIXTURE, "drum": DRUM, "run": RUN, "flow": FLOW}
#: the sections a resolved config holds only when they were given
OPTIONAL = ("flow",)


def _flow_law(cfg, length=1.0, gamma=1.0, v=1.0):
    """The :class:`~fipy_granular.physics.flow.FlowLaw` of a config (grain units, or model
    units with the grain size ``length``, ``gamma`` and ``v``; the shared
    :func:`~fipy_granular.config.flow.flow_from_config`); the paper's without ``[flow]``."""
    return flow_from_config(cfg.get("flow"), length, gamma, v)


def sizes(cfg):
    """Surface cells, the polar bed grid and the bytes of a drum config's arrays, frames, checkpoints."""
    d, r = cfg["drum"], cfg["run"]
    n = d["n"] if d["n"] is not None else default_surface_cells(d["radius"])
    n_rho = max(n // 2, 1)
    n_phi = int(math.ceil(2 * math.pi * d["radius"] / (2 * d["radius"] / n)))
    return bed_sizes(n, n_rho, n_phi, len(cell_state_names(cfg)), r["frames"], r["vtk"])



def duration(cfg):
    """The drum's run time in 1/gamma: run.duration, else run.rotations turns."""
    r = cfg["run"]
    return r["duration"] if r["duration"] is not None else \
        r["rotations"] * 2 * math.pi / cfg["drum"]["omega"]


def estimate(cfg):
    """Resources of a drum config before anything is allocated; the step is the model's rule
    (:func:`~fipy_granular.numerics.stepping.estimate_dt_drum`) with the chord taken as the
    diameter (an upper bound of the steady thin flow)."""
    out = sizes(cfg)
    d, r = cfg["drum"], cfg["run"]
    ds = 2 * d["radius"] / out["n"]
    law = _flow_law(cfg).with_shear(1.0)
    r = {**STEPPING, **r}
    if law.thick:
        dt = estimate_dt_drum_flow(ds, d["omega"], d["radius"], out["n_phi"], r,
                                   law.shear_rate)
    else:
        dt = estimate_dt_drum(ds, d["omega"], d["radius"], out["n_phi"], r)
    out["steps"] = whole_steps(cfg, duration(cfg) / dt, "run.duration"
                               if cfg["run"].get("duration") is not None else "run.rotations",
                               {"fast_uphill": STEPPING["fast_uphill"]})
    return out


def resolve(cfg, base_dir=None):
    """Check every value of a drum config, its memory and its steps."""
    d, r = cfg["drum"], cfg["run"]
    if all(r.get(k) is None for k in STEPPING):  # none given: none kept (the old hash)
        for k in STEPPING:
            r.pop(k, None)
    else:
        r.update({k: v for k, v in STEPPING.items() if r.get(k) is None})
    # the ranges the model's constructor checks too (.sizes, config/base.py: Range); None: a
    # default
    checks = [RADIUS.entry("drum.radius", d["radius"]), FILL.entry("drum.fill", d["fill"]),
              OMEGA.entry("drum.omega", d["omega"], note=OMEGA_UNITS),
              ("drum.n", d["n"] is None or CELLS.holds(d["n"]), CELLS.text()),
              ("drum.surface_layer", d["surface_layer"] is None
               or SURFACE_LAYER.holds(d["surface_layer"]), SURFACE_LAYER.text()),
              INITIAL.entry("drum.initial", d["initial"]),
              ROTATIONS.entry("run.rotations", r["rotations"]),
              ("run.duration", r["duration"] is None or DURATION.holds(r["duration"]),
               DURATION.text())]
    check_run(cfg, checks)
    law = check_flow(cfg) if "flow" in cfg else FlowLaw().with_shear(1.0)
    from .bounds import check_flow_depth  # the model's own rule (grain units: v = 1)
    try:
        check_flow_depth(d["omega"], d["radius"], 1.0, law)
    except ParameterError as exc:
        raise ConfigError(f"drum.{exc}") from None
    m = cfg["mixture"]
    steepest = max(("theta11", "theta22", "theta12", "theta21"), key=lambda k: m[k])
    if m[steepest] + 10.0 >= 89.0:  # the drum's slide angle, its largest repose angle + 10
        raise ConfigError(f"mixture.{steepest} = {quote(m[steepest])}: a drum needs repose "
                          "angles below 79 degrees (its slides start 10 degrees above the "
                          "largest)")
    est = estimate(cfg)
    key = "drum.n" if d["n"] is not None else "drum.radius"
    check_memory(est["memory_bytes"], key, d[key[5:]], f"{est['n_rho']} x {est['n_phi']} bed "
                 "cells", error=ConfigError)
    check_step_limit(cfg, est["steps"], lambda alt: estimate(alt)["steps"], "run.rotations",
                     "; fewer rotations or a coarser drum.n")


def build(cfg):
    """A :class:`~.model.Drum` from a resolved config, and the run plan (model units)."""
    from .model import Drum
    mix = mixture_from_config(cfg["mixture"])
    d, r = cfg["drum"], cfg["run"]
    g, length = mix.gamma, mix.grain_size
    model = Drum(mix, d["radius"] * length, fill=d["fill"], omega=d["omega"] * g, n=d["n"],
                 surface_layer=None if d["surface_layer"] is None else d["surface_layer"] * length,
                 initial=d["initial"], cfl=r["cfl"], gamma_dt=r["gamma_dt"],
                 flow=_flow_law(cfg, length, g, mix.v),
                 **{k: r.get(k, v) for k, v in STEPPING.items()})
    return model, dict(until=duration(cfg) / g, grain_size=length, gamma=g)
