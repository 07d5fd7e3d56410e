"""fipy_granular: segregation and stratification of granular mixtures poured into a silo.

The canonical model of Boutreux, Makse and de Gennes, "Surface flows of
granular mixtures III".  The public namespace:

- :class:`Mixture` and :mod:`presets` - the collision matrix and the paper's cases;
- :func:`steady_fill`, :func:`power_law_exponent` - the steady filling of a silo;
"""

from . import presets
from .mixture import Mixture, ParameterError
from .steady import (SteadyProfile, fit_power_law, local_exponent, minimal_model_profile,
                     power_law_exponent, steady_fill)

__version__ = "0.1.0"

__all__ = ["Mixture", "ParameterError", "presets", "SteadyProfile", "steady_fill",
           "power_law_exponent", "fit_power_law", "local_exponent", "minimal_model_profile",
           "__version__"]
