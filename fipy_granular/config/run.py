"""The ``[run]`` keys the geometries share, and their checks.

Each geometry's schema takes its ``[run]`` from :data:`RUN` (the keys it
uses, help texts it may sharpen); :func:`check_run` checks the shared ones
(frames, cadences, the step control of :mod:`fipy_granular.numerics.stepping`,
whose checks are the models' own).
"""

from ..errors import ConfigError, ParameterError
from ..numerics.stepping import check_reference, check_stepping
from .base import LIMITS, check_all, shown

__all__ = ["RUN", "check_run", "run_keys", "COORDINATES", "DEFAULT_RISE"]

#: the values of ``run.coordinates``: the series' points in grain sizes (the default, the
#: files as always) or in metres (a config with ``[units]``)
COORDINATES = ("grains", "physical")

#: the default ``run.rise`` (grain sizes); also the rise the Python API's default deposit
#: height has room for (``fg.Silo``, ``fg.CylindricalSilo`` without ``height``)
DEFAULT_RISE = 50.0

#: the [run] keys: key -> (type, default, unit and meaning[, unit kind])
RUN = {
    "rise": (float, DEFAULT_RISE, "grain sizes: pour until the surface has risen this much over a "
                          f"heap resting on the wall (approximate), <= {LIMITS['rise']:g}", "length"),
    "duration": (float, None, "1/gamma: simulated time to run (overrides rise), "
                              f"<= {LIMITS['duration']:g}; a run of more than about "
                              f"{LIMITS['steps']:g} time steps is refused", "time"),
    "frames": (int, 40, "number of output frames (ParaView series, checkpoints), 1 to "
                        f"{LIMITS['frames']}"),
    "vtk": (bool, True, "write the ParaView series"),
    "output": (str, None, "the 2-D silo's series: 'vtk' (.pvd of .vti/.vtp) or 'xdmf' "
                          "(one XDMF + HDF5 series of the deposit); default by size: 'vtk' "
                          "up to 250,000 deposit cells, 'xdmf' past it"),
    "precision": (str, None, "'float64' or 'float32' for the arrays of the frames meant for "
                             "viewing (checkpoints are always exact); default by size: "
                             "'float64' up to 250,000 deposit cells, 'float32' past it"),
    "fields": (str, None, "'all' cell arrays of the deposit in each frame, or 'lab': phi1, "
                          "fill, t_laid only (a third of the size); default by size: 'all' "
                          "up to 250,000 deposit cells, 'lab' past it"),
    "coordinates": (str, None, "the points of the ParaView series (VTK, XDMF, the "
                               "cylinder's 3-D view): 'grains' (default: grain sizes d) or "
                               "'physical' (metres, the grain size of [units] times the "
                               "grain units; needs [units]); the arrays and times stay in "
                               "grain units either way"),
    "pictures": (bool, True, "write the pictures at the end (silo and cylinder: deposit.png, "
                             "profiles.png; drum: drum.png, segregation.png, drum.gif)"),
    "checkpoint_seconds": (float, 30.0, "wall-clock seconds between checkpoints (taken at "
                                        "frames; 0: at every frame), <= 1e7", "wall_time"),
    "stepping": (str, "fast", "'fast' (the exchange integrated exactly over a step, steps "
                              "limited by the outflow and uphill CFL numbers) or "
                              "'reference' (the explicit scheme: cfl and gamma_dt)"),
    "fast_cfl": (float, 1.0, "fast stepping: outflow CFL number v n dt/dx, in (0, 1]"),
    "fast_uphill": (float, 0.8, "fast stepping: uphill CFL number gamma R cos^2(theta) "
                                "dt/dx, in (0, 1]"),
    "cfl": (float, 0.2, "reference stepping: convection CFL number v dt/dx, in (0, 0.5]"),
    "gamma_dt": (float, 0.1, "reference stepping: largest gamma dt, in (0, 0.5]"),
    "backend": (str, "numba", "'numba' (compiled loop) or 'fipy' (FiPy terms, slow)"),
}


#: the [run] keys each stepping reads: the other stepping's keys do nothing in a run
STEPPING_KEYS = {"fast": ("fast_cfl", "fast_uphill"), "reference": ("cfl", "gamma_dt")}


def stepping_notes(cfg, defaults=None):
    """A one-line note on the keys of the stepping a config does not use, where they differ
    from their defaults (``run.cfl = 0.1`` under ``run.stepping = "fast"`` changes nothing);
    ``defaults`` overrides :data:`RUN`'s (the drum's ``fast_uphill``)."""
    r = cfg.get("run") or {}
    stepping = r.get("stepping")
    if stepping not in STEPPING_KEYS:
        return []
    defaults = {**{k: RUN[k][1] for keys in STEPPING_KEYS.values() for k in keys},
                **(defaults or {})}
    unused = [k for other, keys in STEPPING_KEYS.items() if other != stepping for k in keys
              if r.get(k) is not None and r[k] != defaults[k]]
    if not unused:
        return []
    given = " and ".join(f"run.{k} = {shown(r[k])}" for k in unused)
    own = " and ".join(f"run.{k}" for k in STEPPING_KEYS[stepping])
    return [f"{given}: not used by run.stepping = {shown(stepping)}, whose step is set by "
            f"{own}"]


def whole_steps(cfg, steps, fallback, defaults=None):
    """``ceil(steps)`` of a config's estimate, or a one-line ConfigError where it is not
    finite (``run.fast_cfl = 1e-320``: an OverflowError before): naming the key of the
    stepping the config uses that lies furthest below its default (``defaults`` overrides
    :data:`RUN`'s), else ``fallback`` (the key that sets the run's length)."""
    import math
    if math.isfinite(steps):
        return int(math.ceil(steps))
    r = cfg.get("run") or {}
    defaults = {**{k: RUN[k][1] for keys in STEPPING_KEYS.values() for k in keys},
                **(defaults or {})}
    own = STEPPING_KEYS.get(r.get("stepping") or "reference", ())
    low = sorted((r[k] / defaults[k], k) for k in own
                 if isinstance(r.get(k), float) and r[k] / defaults[k] < 1e-6)
    key = f"run.{low[0][1]}" if low else fallback
    section, field = key.split(".")
    advice = "raise it" if low else "shorten the run"
    raise ConfigError(f"{key} = {shown(cfg[section][field])}: the run would take {steps:g} "
                      f"time steps, more than the limit of {LIMITS['steps']:.3g}; {advice}")


def run_keys(*names, **changed):
    """The entries of :data:`RUN` named (in that order), with ``changed`` ones replaced."""
    out = {k: RUN[k] for k in names}
    out.update(changed)
    return out


def check_run(cfg, checks=()):
    """``checks`` (``[(key, ok, why)]``, :func:`.base.check_all`), then the shared [run] keys.

    The step control
    (``cfl``, ``gamma_dt``, ``stepping``, ``fast_cfl``,
    ``fast_uphill``, where the section has them) is checked by the models'
    own functions (:func:`~fipy_granular.numerics.stepping.check_reference`,
    :func:`~fipy_granular.numerics.stepping.check_stepping`), their message
    given the key's section.
    """
    r = cfg["run"]
    check_all(cfg, list(checks) + [
        ("run.frames", 1 <= r["frames"] <= LIMITS["frames"],
         f"must lie in [1, {LIMITS['frames']}]"),
        ("run.checkpoint_seconds", 0 <= r["checkpoint_seconds"] <= LIMITS["checkpoint_seconds"],
         f"must lie in [0, {LIMITS['checkpoint_seconds']:g}]")])
    try:
        check_reference(r["cfl"], r["gamma_dt"])
        if "stepping" in r:
            check_stepping(r["stepping"], r["fast_cfl"], r["fast_uphill"])
    except ParameterError as exc:
        raise ConfigError(f"run.{exc}") from None
    if "coordinates" in r:
        check_all(cfg, [("run.coordinates", r["coordinates"] in (None,) + COORDINATES,
                         "must be 'grains' or 'physical'")])
        if r["coordinates"] in (None, "grains"):
            # the default stays out of the resolved config: its hash (and the resume of a
            # run made before the key) is unchanged
            del r["coordinates"]
    if "backend" in r:
        check_all(cfg, [("run.backend", r["backend"] in ("numba", "fipy"),
                         "must be 'numba' or 'fipy'")])
