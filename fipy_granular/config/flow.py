"""The ``[flow]`` keys (the flow law of the rolling phase) and their checks.

Schema entries ``key -> (type, default, unit and meaning[, unit kind])`` as in
:mod:`.run`; the checks are the model's own (:class:`fipy_granular.physics.flow.FlowLaw`),
their message given the section.  Grain units: ``exchange_depth`` in grain sizes
``d``, ``shear_rate`` in units of gamma, ``stop_angle`` and ``start_angle`` in
degrees, ``percolation_speed`` in units of v (or laboratory units with a ``[units]``
section).  docs/model.md, section 6.10.
"""

import copy
import math

from ..errors import ConfigError, ParameterError, quote
from ..physics.flow import NEW_KEYS, SHEAR_RATE, FlowLaw

__all__ = ["FLOW", "check_flow", "flow_from_config", "cell_state_names", "flow_notes",
           "shear_blame", "nominal_fastest", "check_step_limit"]

#: the [flow] keys
FLOW = {
    "law": (str, "thin", "'thin' (every rolling grain at v, the paper's) or 'thick' (a "
                         "linear velocity profile, flux shear_rate R^2 / 2; Boutreux, "
                         "Raphael and de Gennes, PRE 58, 4692 (1998))"),
    "exchange_depth": (float, None, "grain sizes: only a sublayer this thick exchanges grains "
                                    "with the static phase (BRdG); absent: the whole layer, "
                                    "the paper's exchange", "length"),
    "shear_rate": (float, SHEAR_RATE, "units of gamma: the thick law's velocity gradient "
                                      "(default sqrt(g/d) with v = sqrt(g d), the scale BRdG "
                                      "take; docs/model.md, section 6.10)", "rate"),
    "stop_angle": (float, None, "degrees: below it a rolling layer comes to rest at the rate "
                                "gamma (stop_angle - theta) R; absent: no stopping", "angle"),
    "percolation_speed": (float, None, "units of v: the percolation velocity of the small "
                                       "grains through the rolling layer; the screening "
                                       "builds up at the rate percolation_speed / R (Savage "
                                       "and Lun; Fan et al. 2012, 2014); absent: the paper's "
                                       "instant screening", "speed"),
    "start_angle": (float, None, "degrees, > stop_angle: a static surface starts flowing "
                                 "only above it, a flowing one stops below stop_angle "
                                 "(hysteresis); absent: none", "angle"),
}


def check_flow(cfg):
    """The [flow] section of a config (grain units): one-line ConfigError naming the key."""
    f = cfg["flow"]
    if f["law"] == "thin" and f["shear_rate"] != SHEAR_RATE:
        # the default stands for "absent" (a resolved config always holds it)
        raise ConfigError(f"flow.shear_rate = {quote(f['shear_rate'])}: flow.law = "
                          f"{quote(f['law'])} does not use it (every rolling grain moves at "
                          "v); set flow.law = \"thick\" or leave flow.shear_rate out")
    try:
        law = FlowLaw(f["law"], f["exchange_depth"],
                      f["shear_rate"] if f["law"] == "thick" else None, f["stop_angle"],
                      f.get("percolation_speed"), f.get("start_angle"))
        law.check_ranges()  # grain units: the model's own ranges (FlowLaw.for_mixture)
    except ParameterError as exc:
        raise ConfigError(f"flow.{exc}") from None
    for key in NEW_KEYS:  # keys added after [flow] was released: absent, they stay out of
        if f.get(key) is None:  # the resolved config, so its hash (and old runs' resume) keep
            f.pop(key, None)
    return law


def flow_from_config(f, d, gamma, v):
    """The model's :class:`FlowLaw` of a resolved ``[flow]`` section (grain units) for
    grains of size ``d``, collision rate ``gamma`` and speed ``v`` (model units); the
    paper's law when ``f`` is None."""
    if not f:
        return FlowLaw()
    depth, shear, speed = f["exchange_depth"], f["shear_rate"], f.get("percolation_speed")
    return FlowLaw(f["law"], None if depth is None else depth * d,
                   None if shear is None or f["law"] != "thick" else shear * gamma,
                   f["stop_angle"],
                   None if speed is None else speed * v, f.get("start_angle"))


def cell_state_names(cfg):
    """The per-cell state variables a config's flow law needs in its checkpoints
    (:attr:`FlowLaw.cell_states`, without building the law)."""
    f = cfg.get("flow") or {}
    return tuple(name for key, name in NEW_KEYS.items() if f.get(key) is not None)



def nominal_fastest(cfg):
    """The largest diagonal rate the reference step meets with a config's law, in units of
    gamma, for the step estimates (:func:`~fipy_granular.numerics.stepping.estimate_dt_slab`).

    0 without stopping: the exchange rates ``|M_aa|`` stay below gamma and the step is
    ``gamma_dt / gamma`` (the paper's law; measured within 1% of the steps taken).  With
    ``stop_angle`` (and ``start_angle``) the stopping rate ``gamma (stop - theta)`` adds
    to them (docs/model.md, sections 6.10 and 6.10.2): at most ``gamma`` times the larger
    angle in radians, on a flat floor (theta = 0), where a fill starts; so
    ``1 + radians(max(stop_angle, start_angle))``.  With it the reference stepping's
    estimate of the 2-D silo and the cylinder went from 1.4-1.6 times too few steps to
    0.97 (tests/test_probe3.py).  Not the drum's: its surface lies near the repose angles,
    where stopping is slow (its estimate with stopping was within 10% without it).
    """
    f = cfg.get("flow") or {}
    angles = [a for a in (f.get("stop_angle"), f.get("start_angle")) if a is not None]
    return 1.0 + math.radians(max(angles)) if angles else 0.0


def shear_blame(cfg, steps, limit, steps_of):
    """Whether the thick law's ``flow.shear_rate`` drives a run past a step limit.

    A larger shear rate makes the thick layer faster (wave speed ``shear_rate R``,
    docs/model.md, section 6.10) and the step shorter.  ``steps`` is the estimate that
    exceeded ``limit``, ``steps_of(cfg)`` the estimate of a config (the same function).
    Returns ``(leads, clause)``: ``leads`` when the run at the default shear rate
    (:data:`~fipy_granular.physics.flow.SHEAR_RATE`) would be within the limit (then
    flow.shear_rate is the key to name), ``clause`` the words a refusal adds ("" unless the
    law is thick and its shear rate takes at least twice the default's steps).
    """
    f = cfg.get("flow") or {}
    if f.get("law") != "thick" or not f["shear_rate"] > SHEAR_RATE:
        return False, ""
    alt = copy.deepcopy(cfg)
    alt["flow"]["shear_rate"] = SHEAR_RATE
    base = steps_of(alt)
    if not steps >= 2.0 * base:
        return False, ""
    return base <= limit, (f"; flow.shear_rate = {f['shear_rate']:g} gamma takes about "
                           f"{steps / base:.3g} times the steps of the default "
                           f"{SHEAR_RATE:g} gamma (a faster thick layer, shorter steps)")


def check_step_limit(cfg, steps, steps_of, run_key, advice=""):
    """Refuse a config whose run would take more than ``LIMITS["steps"]`` time steps.

    One line naming ``flow.shear_rate`` where it drives the run past the limit
    (:func:`shear_blame`, with ``steps_of`` the estimate of a config), else
    ``run.duration`` if the config gives it, else ``run_key`` (``run.rise``,
    ``run.rotations``); ``advice`` is added after the limit.  The cylinder's and the
    drum's check (the 2-D silo's blames more keys: its schema's ``_check_steps``).
    """
    from .base import LIMITS
    limit = LIMITS["steps"]
    if not steps > limit:
        return
    leads, clause = shear_blame(cfg, steps, limit, steps_of)
    key = ("flow.shear_rate" if leads else
           "run.duration" if cfg["run"]["duration"] is not None else run_key)
    section, field = key.split(".")
    raise ConfigError(f"{key} = {quote(cfg[section][field])}: about {steps:.3g} time steps, "
                      f"more than {limit:g}{advice}{clause}")


def flow_notes(cfg):
    """One-line notes on a config's [flow] that runs but may not mean what its user thinks.

    A cap (``exchange_depth``) without ``stop_angle``: where the cap binds, rolling grains
    pile up without limit (docs/model.md, section 6.10: 169 times the steady layer in the
    2-D silo, 40 times in the drum), and a run may end with most of its feed still rolling.
    """
    f = cfg.get("flow") or {}
    if f.get("exchange_depth") is not None and f.get("stop_angle") is None:
        return [f"flow.exchange_depth = {f['exchange_depth']:g} d without flow.stop_angle: "
                "where the cap binds, rolling grains pile up without limit and the run may "
                "end with most of its feed still rolling (docs/model.md, section 6.10), and "
                "the step estimate, made with the steady layer, may be far too low (up to 90 "
                "times, measured); set flow.stop_angle to let a thick layer stop"]
    return []
