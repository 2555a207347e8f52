"""The hump designer (``roadvib design``): a traffic-calming profile that spares the
neighbours.

:mod:`~roadvib.design.shapes` builds parametrised hump profiles and measures them;
:mod:`~roadvib.design.frames` holds the legal limits they must keep, with their sources;
:mod:`~roadvib.design.calming` judges how a passenger car feels them;
:mod:`~roadvib.design.vibration` how the heavy vehicles' crossings shake the site;
:mod:`~roadvib.design.optimise` searches the families; :mod:`~roadvib.design.spec` reads a
design file, :mod:`~roadvib.design.run` runs it and :mod:`~roadvib.design.outputs` and
:mod:`~roadvib.design.report` write what it found.

From Python without a file: ``from_dict(data, site=scenario)`` (a scenario object, or its
data) and ``run_design(design)``, which returns a :class:`DesignResult` and writes nothing
unless given a folder (``docs/python.md``, task 6).

On top of the runner: it may import :mod:`roadvib.runner`, :mod:`roadvib.scenario`, the
generation modules, :mod:`roadvib.reception` and :mod:`roadvib.report`'s figure helpers,
never :mod:`roadvib.cli` or sweeps.
"""

from roadvib.design.frames import FRAMES, KINDS, LegalFrame, ShapeRule, custom_frame
from roadvib.design.run import DesignResult, run_design
from roadvib.design.shapes import (
    FAMILIES,
    RAMP_SHAPES,
    ShapeFamily,
    bspline_family,
    frame_check,
    geometry,
    hump_form,
    ramp_shape_name,
    violations,
)
from roadvib.design.spec import Design, DesignError, from_dict, load

__all__ = [
    "FAMILIES",
    "FRAMES",
    "KINDS",
    "RAMP_SHAPES",
    "Design",
    "DesignError",
    "DesignResult",
    "LegalFrame",
    "ShapeFamily",
    "ShapeRule",
    "bspline_family",
    "custom_frame",
    "frame_check",
    "from_dict",
    "geometry",
    "hump_form",
    "load",
    "ramp_shape_name",
    "run_design",
    "violations",
]
