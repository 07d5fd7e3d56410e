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

from . import presets  # noqa: E402 (the version first: job.py reads it)
from .analysis import layer_measurement, layers, run_metrics, segregation_front
from .config import ConfigError
from .config import load as load_config
from .config import resolve as resolve_config
from .job import run_job
from .mixture import Mixture, ParameterError
from .controller import Controller, frame_times
from .silo import Silo, SimulationError, fill_duration
from .cylinder import CylindricalSilo, fill_duration_cylindrical
from .drum import Drum
from .sweep import sweep
from .steady import (PowerLaw, SteadyProfile, fit_power_law, local_exponent,
                     minimal_model_profile, power_law, power_law_exponent, steady_fill)
from .steady_cylindrical import CylindricalSteadyProfile, steady_fill_cylindrical
from .config import estimate as estimate_run
from .errors import CheckpointError, OutputError, WriteError


__all__ = ["Mixture", "ParameterError", "presets", "Silo", "SimulationError", "fill_duration",
           "CylindricalSilo", "fill_duration_cylindrical", "Drum",
           "Controller", "frame_times", "layers",
           "segregation_front", "layer_measurement", "run_metrics", "ConfigError",
           "CheckpointError", "OutputError", "WriteError", "estimate_run", "load_config", "resolve_config", "run_job", "sweep",
           "SteadyProfile", "steady_fill", "power_law", "PowerLaw",
           "CylindricalSteadyProfile", "steady_fill_cylindrical",
           "power_law_exponent", "fit_power_law", "local_exponent", "minimal_model_profile",
           "__version__"]
