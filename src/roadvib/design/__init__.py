"""The hump designer: shape families, legal frames and (later) calming and optimisation.

:mod:`~roadvib.design.shapes` builds parametrised hump profiles and measures them;
:mod:`~roadvib.design.frames` holds the legal limits they must keep, with their sources.
"""

from roadvib.design.frames import FRAMES, LegalFrame, custom_frame
from roadvib.design.shapes import (
    FAMILIES,
    RAMP_SHAPES,
    ShapeFamily,
    bspline_family,
    geometry,
    ramp_shape_code,
    violations,
)

__all__ = [
    "FAMILIES",
    "FRAMES",
    "RAMP_SHAPES",
    "LegalFrame",
    "ShapeFamily",
    "bspline_family",
    "custom_frame",
    "geometry",
    "ramp_shape_code",
    "violations",
]
