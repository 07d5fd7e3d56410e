"""fipy_granular: segregation and stratification of granular mixtures poured into a silo.

The canonical model of Boutreux, Makse and de Gennes, "Surface flows of
granular mixtures III".  The public namespace:

- :class:`Mixture` and :mod:`presets` - the collision matrix and the paper's cases;
- :func:`steady_fill`, :func:`power_law`, :func:`power_law_exponent` - the steady
  filling of a silo; :func:`steady_fill_cylindrical` - of a cylindrical silo;
- :class:`Silo` - time-dependent filling, the deposit in the cross-section;
  :func:`fill_duration` - how long a pour takes to raise the surface;
- :class:`CylindricalSilo` - a cylinder filled from a central spout, the deposit in
  the (r, z) section; :class:`Drum` - a thin rotating drum;
- :class:`Controller` - the one owner of time (frames, checkpoints, stops) that
  drives any model;
- :func:`layer_measurement` (the one definition of a layer count), :func:`layers`,
  :func:`segregation_front`, :func:`run_metrics` - reading a deposit;
- :func:`load_config`, :func:`resolve_config`, :func:`estimate_run`, :func:`run_job` -
  configured runs, as ``fipy-granular run`` does them;
- the errors (:mod:`fipy_granular.errors`): ParameterError, ConfigError,
  CheckpointError, OutputError (exit status 2), WriteError, SimulationError (1);
- :func:`sweep` - parameter studies on Dask.
"""

__version__ = "0.1.0"

import importlib
import sys
import types

#: the public names, and where each lives (module, name there)
_EXPORTS = {
    "Mixture": ("mixture", "Mixture"), "ParameterError": ("mixture", "ParameterError"),
    "Silo": ("silo", "Silo"), "SimulationError": ("silo", "SimulationError"),
    "fill_duration": ("silo", "fill_duration"),
    "CylindricalSilo": ("cylinder", "CylindricalSilo"),
    "fill_duration_cylindrical": ("cylinder", "fill_duration_cylindrical"),
    "Drum": ("drum", "Drum"),
    "Controller": ("controller", "Controller"), "frame_times": ("controller", "frame_times"),
    "layers": ("analysis", "layers"), "segregation_front": ("analysis", "segregation_front"),
    "layer_measurement": ("analysis", "layer_measurement"),
    "run_metrics": ("analysis", "run_metrics"),
    "ConfigError": ("config", "ConfigError"), "load_config": ("config", "load"),
    "resolve_config": ("config", "resolve"), "estimate_run": ("config", "estimate"),
    "CheckpointError": ("errors", "CheckpointError"), "OutputError": ("errors", "OutputError"),
    "WriteError": ("errors", "WriteError"),
    "run_job": ("job", "run_job"), "sweep": ("sweep", "sweep"),
    "SteadyProfile": ("steady", "SteadyProfile"), "steady_fill": ("steady", "steady_fill"),
    "power_law": ("steady", "power_law"), "PowerLaw": ("steady", "PowerLaw"),
    "power_law_exponent": ("steady", "power_law_exponent"),
    "fit_power_law": ("steady", "fit_power_law"), "local_exponent": ("steady", "local_exponent"),
    "minimal_model_profile": ("steady", "minimal_model_profile"),
    "CylindricalSteadyProfile": ("steady_cylindrical", "CylindricalSteadyProfile"),
    "steady_fill_cylindrical": ("steady_cylindrical", "steady_fill_cylindrical"),
}

__all__ = ["presets", *_EXPORTS, "__version__"]


def __getattr__(name):
    """The public names are imported when first used (PEP 562).

    ``import fipy_granular`` and the command line start in milliseconds (numba,
    FiPy and SciPy load with the first model), and a Ctrl-C while they load
    reaches the command line's handler instead of giving a traceback.
    Submodules (``fipy_granular.presets``, ``.analysis``...) load the same way.
    """
    if name in _EXPORTS:
        module, attr = _EXPORTS[name]
        value = getattr(importlib.import_module(f".{module}", __name__), attr)
        globals()[name] = value
        return value
    if not name.startswith("_"):
        try:
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))


class _Package(types.ModuleType):
    """The package's module type: the name ``sweep`` stays the function.

    Importing the submodule ``fipy_granular.sweep`` makes Python set the
    package's attribute ``sweep`` to that module; the function of the same
    name is the public one (``fg.sweep(...)``), as when it was imported
    eagerly.  The submodule is in ``sys.modules`` all the same.
    """

    def __setattr__(self, name, value):
        if name in _EXPORTS and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
