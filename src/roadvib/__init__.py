"""roadvib: prediction of road-traffic-induced ground-borne vibration.

The package follows the physics in three phases (``docs/architecture.md``):

1. generation   -- :mod:`roadvib.profiles`, :mod:`roadvib.vehicles`, :mod:`roadvib.loads`
2. propagation  -- :mod:`roadvib.ground`, :mod:`roadvib.fem`; the result crosses to
   reception as :class:`roadvib.motion.GroundMotion`
3. reception    -- :mod:`roadvib.metrics`, :mod:`roadvib.standards`,
   :mod:`roadvib.assessment`

Rough roads as spectra and traffic over a day: :mod:`roadvib.stochastic`.

On top: :mod:`roadvib.scenario` (files -> objects), :mod:`roadvib.runner` (orchestration),
:mod:`roadvib.results`, :mod:`roadvib.report`, :mod:`roadvib.sweep`, :mod:`roadvib.design`
(the hump designer), :mod:`roadvib.cli`.

All quantities in the API are SI: m, s, kg, N, Pa, Hz, m/s.
"""

import importlib
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("roadvib")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

#: The submodules, loaded on first use (``roadvib.metrics.ppv`` after ``import roadvib``),
#: so that importing the package stays cheap (scipy's ``__getattr__`` style).
_SUBMODULES = (
    "assessment",
    "cli",
    "design",
    "empirical",
    "fem",
    "ground",
    "loads",
    "metrics",
    "motion",
    "signals",
    "profiles",
    "report",
    "results",
    "runner",
    "scenario",
    "schema",
    "standards",
    "stochastic",
    "sweep",
    "vehicles",
    "weighting",
)

__all__ = ["__version__", *_SUBMODULES]


def __getattr__(name):
    if name in _SUBMODULES:
        return importlib.import_module(f"roadvib.{name}")
    raise AttributeError(f"module 'roadvib' has no attribute {name!r}")


def __dir__():
    return __all__
