"""roadvib: prediction of road-traffic-induced ground-borne vibration.

The package follows the physics in three phases (see ``DESIGN.md``):

1. generation   -- :mod:`roadvib.profiles`, :mod:`roadvib.vehicles`, :mod:`roadvib.loads`
2. propagation  -- :mod:`roadvib.ground`
3. reception    -- :mod:`roadvib.metrics`, :mod:`roadvib.standards`

All quantities in the API are SI: m, s, kg, N, Pa, Hz, m/s.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("roadvib")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
