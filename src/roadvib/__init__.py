"""roadvib: prediction of road-traffic-induced ground-borne vibration.

The package follows the physics in three phases (``docs/architecture.md``):

1. generation   -- :mod:`roadvib.profiles`, :mod:`roadvib.road`, :mod:`roadvib.vehicles`,
   :mod:`roadvib.loads` (the road, the vehicle, the moving axle loads)
2. propagation  -- :mod:`roadvib.ground`, :mod:`roadvib.fem`; the result crosses to
   reception as :class:`roadvib.motion.GroundMotion`
3. reception    -- :mod:`roadvib.reception` (signals, weightings, metrics, standards, the
   assessment, a day of traffic, the empirical model, the building)

Rough roads as spectra, between propagation and reception: :mod:`roadvib.stochastic`.

On top: :mod:`roadvib.scenario` (files -> objects), :mod:`roadvib.preflight`,
:mod:`roadvib.runner` (orchestration), :mod:`roadvib.results`, :mod:`roadvib.report`,
:mod:`roadvib.sweep`, :mod:`roadvib.design` (the hump designer), :mod:`roadvib.cli`.

The main names at the top level (loaded on first use, so ``import roadvib`` stays cheap;
``docs/python.md`` uses them):

- ``roadvib.Material``, ``roadvib.Layer``, ``roadvib.HalfSpace``,
  ``roadvib.LayeredHalfSpace`` -- the ground (:mod:`roadvib.ground`)
- ``roadvib.Profile`` -- a road profile (:mod:`roadvib.profiles`)
- ``roadvib.MovingLoads`` -- the axle loads of a pass (:mod:`roadvib.loads`)
- ``roadvib.GroundMotion`` -- the motion at the receivers (:mod:`roadvib.motion`)
- ``roadvib.load_scenario(path)`` -- a scenario file read and checked
  (:func:`roadvib.scenario.load`)
- ``roadvib.load_results(folder)`` -- a result folder of ``roadvib run`` read back into
  objects (:func:`roadvib.results.load`)

All quantities in the API are SI: m, s, kg, N, Pa, Hz, m/s.
"""

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import Any

try:
    __version__ = version("roadvib")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

#: The submodules, loaded on first use (``roadvib.ground`` after ``import roadvib``),
#: so that importing the package stays cheap (scipy's ``__getattr__`` style).
_SUBMODULES = (
    "cli",
    "design",
    "fem",
    "ground",
    "loads",
    "motion",
    "preflight",
    "profiles",
    "reception",
    "report",
    "results",
    "road",
    "runner",
    "scenario",
    "stochastic",
    "sweep",
    "vehicles",
)

#: The reception modules by their short names (``roadvib.metrics.ppv``), loaded on first use
#: like the submodules. Their import path is ``roadvib.reception.<name>``.
_RECEPTION = (
    "assessment",
    "empirical",
    "exposure",
    "metrics",
    "signals",
    "standards",
    "weighting",
)

#: roadvib's warning categories (``warnings.filterwarnings("error", category=...)``).
_WARNINGS = (
    "RoadvibWarning",
    "AccuracyWarning",
    "AssumptionWarning",
    "InputWarning",
    "CostWarning",
)

#: The main names at the top level: name -> (module, attribute), loaded on first use.
#: A small, stable set (documented above and in ``docs/python.md``).
_MAIN = {
    "Material": ("roadvib.ground", "Material"),
    "Layer": ("roadvib.ground", "Layer"),
    "HalfSpace": ("roadvib.ground", "HalfSpace"),
    "LayeredHalfSpace": ("roadvib.ground", "LayeredHalfSpace"),
    "Profile": ("roadvib.profiles", "Profile"),
    "MovingLoads": ("roadvib.loads", "MovingLoads"),
    "GroundMotion": ("roadvib.motion", "GroundMotion"),
    "load_scenario": ("roadvib.scenario", "load"),
    "load_results": ("roadvib.results", "load"),
}

__all__ = ["__version__", *_MAIN, *_SUBMODULES, *_RECEPTION, *_WARNINGS]


def __getattr__(name: str) -> Any:
    if name in _MAIN:
        module, attribute = _MAIN[name]
        return getattr(importlib.import_module(module), attribute)
    if name in _SUBMODULES:
        return importlib.import_module(f"roadvib.{name}")
    if name in _RECEPTION:
        return importlib.import_module(f"roadvib.reception.{name}")
    if name in _WARNINGS:
        return getattr(importlib.import_module("roadvib._checks"), name)
    raise AttributeError(f"module 'roadvib' has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
