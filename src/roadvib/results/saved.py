"""A result folder read back into objects: what ``roadvib run`` computed, in a notebook.

:func:`load` reads ``results.json`` and ``data.npz`` (both checked by
:mod:`roadvib.results.folder`) and gives, per case, the road :class:`~roadvib.profiles.Profile`
the vehicle followed, its :class:`~roadvib.loads.MovingLoads` (the whole pass, one row per
axle, as ``CaseResult.loads``), the :class:`~roadvib.motion.GroundMotion` at the receivers
(with the metadata and processing history of the run), the receiver metrics as the dict of
arrays :func:`roadvib.reception.assessment.receiver_metrics` returns, and the document's
entries (verdicts, warnings, building blocks). The arrays are ``data.npz``'s own (every
sample at the full rate), the numbers ``results.json``'s (written by their shortest repr:
the same floats).

A folder written before ``data.npz`` kept the loads' static forces, wheel lines, axle numbers
and the motion's provenance reads too: the static loads then come from ``results.json``, the
line of each axle is the middle of the case's wheel lines (the vehicle's centre line, where
a symmetric vehicle's axles run) and the metadata and history are empty.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib.loads import MovingLoads
from roadvib.motion import GroundMotion
from roadvib.profiles import Profile
from roadvib.results.folder import ResultsFolderError, read_arrays, read_document

__all__ = ["SavedCase", "SavedResults", "load"]

#: The receiver metrics (``receiver_metrics`` keys) and their names in ``results.json``.
_METRIC_KEYS = {
    "ppv_m_s": "ppv_m_s",
    "peak_displacement_m": "peak_displacement_m",
    "dominant_frequency_hz": "dominant_frequency_hz",
    "dominant_frequency_method": "dominant_frequency_method",
    "band_velocity_m_s": "band_velocity_m_s",
    "band_level_db": "band_level_db_re_1e-9_m_s",
    "band_energy_m2_s": "band_energy_m2_s",
    "building_band_velocity_m_s": "building_band_velocity_m_s",
    "wm_event_maximum_m_s2": "wm_event_maximum_m_s2",
    "vdv_wb_m_s175": "vdv_wb_m_s175",
    "evdv_wb_m_s175": "evdv_wb_m_s175",
    "fta_level_vdb": "fta_level_vdb",
}
_STATISTICS = (
    "esd_frequency",
    "esd",
    "esd_p05",
    "esd_p95",
    "velocity_std",
    "ppv_levels",
    "ppv_cdf",
)


@dataclass(frozen=True, eq=False)
class SavedCase:
    """One road × vehicle × speed of a saved run.

    Attributes
    ----------
    label : str
        The case's label (``"road · vehicle · 8.33 m/s (30 km/h)"``).
    scenario : int
        Index of its scenario in the document.
    road, vehicle : str
        Road variant and vehicle names.
    speed : float
        Vehicle speed [m/s].
    profile : Profile
        The road the vehicle model followed.
    loads : MovingLoads
        The whole pass, one row per axle (its wheels added up).
    motion : GroundMotion
        At the receivers, named; the metadata and processing of the run.
    metrics : dict
        Per-receiver metrics, arrays over receivers, under the keys of
        :func:`roadvib.reception.assessment.receiver_metrics` (``ppv_m_s``, ``band_level_db``,
        ...; ``band_nominal_hz`` the bands [Hz]).
    receivers : list of dict
        ``results.json``'s receiver entries (assessments, building block).
    document : dict
        ``results.json``'s case entry.
    buildings : dict
        Receiver index -> GroundMotion at each location of its building.
    statistics : dict or None
        A spectral case's arrays (``esd_frequency`` [Hz], ``esd``, ``esd_p05``, ``esd_p95``
        [m²], ``velocity_std`` [m/s], ``ppv_levels`` [m/s], ``ppv_cdf`` [-]).
    map : dict or None
        The plan-view map (``x_m``, ``y_m`` [m], ``ppv_m_s``, ``building_band_level_db``).
    """

    label: str
    scenario: int
    road: str
    vehicle: str
    speed: float
    profile: Profile
    loads: MovingLoads
    motion: GroundMotion
    metrics: dict[str, Any]
    receivers: list[dict[str, Any]]
    document: dict[str, Any]
    buildings: dict[int, GroundMotion] = field(default_factory=dict)
    statistics: dict[str, npt.NDArray[Any]] | None = None
    map: dict[str, npt.NDArray[Any]] | None = None

    @property
    def warnings(self) -> list[dict[str, Any]]:
        """The case's warnings (``results.json``: kind, message, ...)."""
        return list(self.document.get("warnings", []))

    def __repr__(self) -> str:
        return f"SavedCase({self.label!r}: {self.motion.n_receivers} receiver(s))"


@dataclass(frozen=True, eq=False)
class SavedResults:
    """A saved run: its document and its cases, by index or by label (``saved["road ·
    heavy vehicle · 8 m/s (28.8 km/h)"]``)."""

    folder: Path
    document: dict[str, Any]
    cases: tuple[SavedCase, ...]

    @property
    def labels(self) -> list[str]:
        """The cases' labels, in document order."""
        return [c.label for c in self.cases]

    def __len__(self) -> int:
        return len(self.cases)

    def __iter__(self) -> Iterator[SavedCase]:
        return iter(self.cases)

    def __getitem__(self, key: int | str) -> SavedCase:
        if isinstance(key, str):
            for case in self.cases:
                if case.label == key:
                    return case
            raise KeyError(f"no case labelled {key!r}; the cases: {self.labels}")
        return self.cases[key]

    def __repr__(self) -> str:
        lines = [f"SavedResults({str(self.folder)!r}): {len(self.cases)} case(s)"]
        lines += [f"  [{k}] {label}" for k, label in enumerate(self.labels)]
        return "\n".join(lines)


def _metrics(receivers: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, name in _METRIC_KEYS.items():
        values = [r[name] for r in receivers]
        out[key] = values if key == "dominant_frequency_method" else np.array(values, dtype=float)
    out["band_nominal_hz"] = (
        np.array(receivers[0]["band_nominal_hz"], dtype=float) if receivers else np.array([])
    )
    return out


def _provenance(
    arrays: dict[str, npt.NDArray[Any]], key: str
) -> tuple[dict[str, Any], tuple[dict[str, Any], ...]]:
    if f"{key}_provenance" not in arrays:
        return {}, ()
    saved = json.loads(str(arrays[f"{key}_provenance"]))
    return saved["metadata"], tuple(saved["processing"])


def _loads(arrays: dict[str, npt.NDArray[Any]], key: str, case: dict[str, Any]) -> MovingLoads:
    n_rows = arrays[f"{key}_load_force"].shape[0]
    static = arrays.get(
        f"{key}_load_static_force", np.asarray(case["static_axle_load_n"], dtype=float)
    )
    centre = float(np.mean(case["wheel_lines_m"])) if case.get("wheel_lines_m") else 0.0
    return MovingLoads(
        time=arrays[f"{key}_load_time"],
        position=arrays[f"{key}_load_position"],
        force=arrays[f"{key}_load_force"],
        static_force=static,
        speed=case["speed_m_s"],
        track_offset=arrays.get(f"{key}_load_track_offset", np.full(n_rows, centre)),
        metadata={"vehicle": case["vehicle"]},
        axle=arrays.get(f"{key}_load_axle", np.arange(n_rows)),
    )


def _buildings(
    arrays: dict[str, npt.NDArray[Any]],
    key: str,
    receivers: list[dict[str, Any]],
    motion: GroundMotion,
) -> dict[int, GroundMotion]:
    out: dict[int, GroundMotion] = {}
    for k, rec in enumerate(receivers):
        if "building" not in rec:
            continue
        locations = [loc["name"] for loc in rec["building"]["locations"]]
        out[k] = GroundMotion(
            motion.time,
            np.repeat(motion.receivers[k : k + 1], len(locations), axis=0),
            displacement=arrays[f"{key}_building{k}_displacement"],
            velocity=arrays[f"{key}_building{k}_velocity"],
            acceleration=arrays[f"{key}_building{k}_acceleration"],
            metadata=dict(motion.metadata),
            names=tuple(f"{rec['name']} · {loc}" for loc in locations),
            processing=(*motion.processing, {"step": "building", "receiver": rec["name"]}),
        )
    return out


def _case(arrays: dict[str, npt.NDArray[Any]], key: str, s: int, case: dict[str, Any]) -> SavedCase:
    receivers = case["receivers"]
    metadata, processing = _provenance(arrays, key)
    motion = GroundMotion(
        arrays[f"{key}_time"],
        np.array([[r["x_m"], r["y_m"]] for r in receivers], dtype=float).reshape(-1, 2),
        arrays[f"{key}_displacement"],
        arrays[f"{key}_velocity"],
        arrays[f"{key}_acceleration"],
        metadata,
        tuple(r["name"] for r in receivers),
        processing,
    )
    statistics = None
    if f"{key}_esd" in arrays:
        statistics = {name: arrays[f"{key}_{name}"] for name in _STATISTICS}
    plan = None
    if f"{key}_map_ppv" in arrays:
        plan = {
            "x_m": arrays[f"{key}_map_x"],
            "y_m": arrays[f"{key}_map_y"],
            "ppv_m_s": arrays[f"{key}_map_ppv"],
            "building_band_level_db": arrays[f"{key}_map_band_db"],
        }
    return SavedCase(
        label=case.get("label", key),
        scenario=s,
        road=case["road"],
        vehicle=case["vehicle"],
        speed=float(case["speed_m_s"]),
        profile=Profile(arrays[f"{key}_profile_x"], arrays[f"{key}_profile_z"]),
        loads=_loads(arrays, key, case),
        motion=motion,
        metrics=_metrics(receivers),
        receivers=receivers,
        document=case,
        buildings=_buildings(arrays, key, receivers, motion),
        statistics=statistics,
        map=plan,
    )


def load(folder: str | os.PathLike[str]) -> SavedResults:
    """Read a result folder written by ``roadvib run`` or ``roadvib compare`` into objects.

    Parameters
    ----------
    folder : str or Path
        The folder (``results.json`` and ``data.npz``).

    Returns
    -------
    SavedResults
        The document and its cases (:class:`SavedCase`), in document order.

    Raises
    ------
    ResultsFolderError
        A folder that is not a readable result folder, or whose two files do not match.
    """
    folder = Path(folder)
    doc = read_document(folder)
    arrays = read_arrays(folder)
    cases = []
    try:
        for s, sc in enumerate(doc["scenarios"]):
            for c, case in enumerate(sc["cases"]):
                cases.append(_case(arrays, f"s{s}_c{c}", s, case))
    except (KeyError, IndexError, ValueError, TypeError) as exc:
        raise ResultsFolderError(
            f"{folder}: results.json and data.npz do not match ({type(exc).__name__}: {exc}); "
            "were they written by the same run?"
        ) from None
    return SavedResults(folder, doc, tuple(cases))
