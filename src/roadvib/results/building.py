"""What a building writes into ``results.json``: its description, its transfer functions
and, per location, the numbers and verdicts of the pass (``docs/results.md``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from roadvib.reception.building import Building, BuildingResult

__all__ = ["TRANSFER_FREQUENCIES", "building_entry", "metric_entry"]

#: Frequencies of the transfer functions written to ``results.json`` and drawn in the
#: report [Hz]: 1 to 100 Hz, 200 points per decade (a floor's resonance of 2-5 % damping is
#: 0.04-0.1 f_n wide, so it is resolved).
TRANSFER_FREQUENCIES = np.logspace(0.0, 2.0, 401)


def _list(values: npt.ArrayLike) -> list[float]:
    return [float(v) for v in np.ravel(values)]


def metric_entry(m: Mapping[str, Any], k: int) -> dict[str, Any]:
    """The numbers of row ``k`` of :func:`roadvib.reception.assessment.receiver_metrics` [SI]."""
    return {
        "ppv_m_s": float(m["ppv_m_s"][k]),
        "ppv_mm_s": float(m["ppv_m_s"][k]) * 1e3,
        "peak_displacement_m": float(m["peak_displacement_m"][k]),
        "dominant_frequency_hz": float(m["dominant_frequency_hz"][k]),
        "dominant_frequency_method": m["dominant_frequency_method"][k],
        "band_nominal_hz": _list(m["band_nominal_hz"]),
        "band_velocity_m_s": _list(m["band_velocity_m_s"][k]),
        "band_level_db_re_1e-9_m_s": _list(m["band_level_db"][k]),
        "band_energy_m2_s": _list(m["band_energy_m2_s"][k]),
        "building_band_velocity_m_s": float(m["building_band_velocity_m_s"][k]),
        "wm_event_maximum_m_s2": float(m["wm_event_maximum_m_s2"][k]),
        "vdv_wb_m_s175": float(m["vdv_wb_m_s175"][k]),
        "evdv_wb_m_s175": float(m["evdv_wb_m_s175"][k]),
        "fta_level_vdb": float(m["fta_level_vdb"][k]),
    }


def building_parameters(b: Building) -> dict[str, Any]:
    """What a :class:`~roadvib.reception.building.Building` is: preset, description,
    assumptions, storeys, its foundation and floor parameters (SI units in the keys) and the
    loss per floor [dB]; the ``building`` block and the inputs block share it."""
    fd, fl = b.foundation, b.floor
    return {
        "preset": b.preset,
        "description": b.description,
        "assumptions": list(b.assumptions),
        "storeys": b.storeys,
        "ground_floor": b.ground_floor,
        "foundation": {
            "kind": fd.kind,
            "averaging_width_m": fd.width,
            "rayleigh_speed_m_s": fd.rayleigh_speed,
            "coupling_loss_db": fd.coupling_loss_db,
            "coupling_source": fd.coupling_source,
        },
        "floor": {
            "natural_frequency_hz": fl.natural_frequency,
            "damping_ratio": fl.damping,
            "participation": fl.participation,
            "span_m": fl.span,
        },
        "floor_to_floor_db": [float(v) for v in b.floor_to_floor_db],
    }


def building_entry(result: BuildingResult) -> dict[str, Any]:
    """The ``building`` block of a receiver that is a building
    (:class:`~roadvib.reception.building.BuildingResult`)."""
    b = result.building
    transfers = b.transfers(TRANSFER_FREQUENCIES)
    return {
        **building_parameters(b),
        "transfer": {
            "meaning": "vertical motion at each location per unit free field at the façade",
            "frequency_hz": _list(TRANSFER_FREQUENCIES),
            "magnitude": [_list(np.abs(row)) for row in transfers],
        },
        "locations": [
            {
                "name": loc.name,
                "kind": loc.kind,
                "level": loc.level,
                **metric_entry(result.metrics, j),
                "assessments": [a.as_dict() for a in result.assessments[j]],
            }
            for j, loc in enumerate(b.locations)
        ],
    }
