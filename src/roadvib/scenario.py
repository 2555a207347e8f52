"""Scenario files: a site described in TOML, validated, resolved and run end to end.

A scenario names the road (base profile and features), the vehicles and their speeds, the
ground, the receivers, the analysis settings, the assessment and the outputs, all in SI
(``schema_version = 1``). :func:`load` validates everything at once and raises
:class:`ScenarioError` listing every problem with its key path; :func:`resolve` returns the
data with every default filled in (written next to the results as
``scenario.resolved.toml``). This layer holds no physics: it builds library objects and calls
them.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadvib import __version__, profiles
from roadvib.scenario_schema import (
    DISTANCE_LINE,
    GROUND_METHODS,
    SCHEMA,
    SCHEMA_VERSION,
    STANDARD_NAMES,
)
from roadvib.schema import validate
from roadvib.vehicles import Axle, HalfCar, QuarterCar, RigidBodyVehicle, VehicleModel

__all__ = [
    "DISTANCE_LINE",
    "GROUND_METHODS",
    "SCHEMA",
    "SCHEMA_VERSION",
    "STANDARD_NAMES",
    "Scenario",
    "ScenarioError",
    "VehicleRun",
    "from_dict",
    "load",
    "loads_text",
]


class ScenarioError(ValueError):
    """Invalid scenario: ``problems`` lists every error with its key path."""

    def __init__(self, problems: list[str], source: str = ""):
        self.problems = list(problems)
        self.source = source
        where = f" in {source}" if source else ""
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"{len(self.problems)} problem(s){where}:\n{lines}")


# -- building library objects -------------------------------------------------------------------
@dataclass(frozen=True)
class VehicleRun:
    """One vehicle at one speed."""

    label: str
    vehicle: VehicleModel
    speed: float


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario and the library objects built from it.

    Attributes
    ----------
    data : dict
        Resolved scenario (every default filled in).
    source : Path or None
        The file it came from; relative paths (CSV profiles) resolve against its folder.
    roads : dict of str -> roadvib.profiles.Profile
        The road profiles by variant name (one, named 'road', without variants).
    runs : list of VehicleRun
    propagator : object with ``green_zz`` and ``response``
    receivers : ndarray, shape (n, 2) [m]
    receiver_names : list of str
    """

    data: dict
    source: Path | None
    roads: dict
    runs: list
    propagator: object
    receivers: np.ndarray
    receiver_names: list

    @property
    def title(self) -> str:
        return self.data.get("title") or (self.source.stem if self.source else "scenario")

    def resolved_toml(self) -> str:
        """The resolved scenario as TOML, with the roadvib version that ran it."""
        import tomli_w

        header = (
            f"# resolved by roadvib {__version__}: every default filled in\n"
            "# units: SI (m, s, kg, N, Pa, Hz, m/s)\n"
        )
        return header + tomli_w.dumps({"roadvib_version": __version__, **self.data})


def _build(path: str, errors: list[str], fn, *args, **kwargs):
    """Call a library constructor; attach its ValueError to the key path."""
    try:
        return fn(*args, **kwargs)
    except (ValueError, TypeError) as exc:
        errors.append(f"{path}: {exc}")
        return None


def _build_roads(road: dict, base_dir: Path, errors: list[str]) -> dict:
    """Named road profiles: the base road with its features, once per variant."""
    base_profile = _build_base(road, base_dir, errors)
    if base_profile is None:
        return {}
    variants = road["variants"] or [{"name": "road", "features": []}]
    roads = {}
    for k, variant in enumerate(variants):
        features = [(f"road.features[{i}]", f) for i, f in enumerate(road["features"])]
        features += [
            (f"road.variants[{k}].features[{i}]", f) for i, f in enumerate(variant["features"])
        ]
        if variant["name"] in roads:
            errors.append(f"road.variants[{k}].name: duplicate name {variant['name']!r}")
            continue
        profile = _add_features(base_profile, features, road["dx"], errors)
        if road["contact_length"] > 0:
            profile = _build(
                "road.contact_length", errors, profile.enveloped, road["contact_length"]
            )
        roads[variant["name"]] = profile
    return roads


def _build_base(road: dict, base_dir: Path, errors: list[str]):
    base = road["base"]
    kind = base["type"]
    if kind == "flat":
        profile = _build("road", errors, profiles.flat, road["length"], road["dx"], road["start"])
    elif kind == "iso8608":
        if ("road_class" in base) == ("gd_n0" in base):
            errors.append("road.base: give exactly one of road_class (A-H) and gd_n0 [m3]")
            return None
        profile = _build(
            "road.base",
            errors,
            profiles.iso8608,
            base.get("road_class"),
            road["length"],
            road["dx"],
            base["seed"],
            gd_n0=base.get("gd_n0"),
            waviness=base["waviness"],
            start=road["start"],
        )
    else:
        csv_path = Path(base["path"])
        if not csv_path.is_absolute():
            csv_path = base_dir / csv_path
        profile = _build("road.base.path", errors, profiles.from_csv, csv_path)
        if profile is not None:
            profile = _build("road.dx", errors, profile.resampled, road["dx"])
    return profile


def _add_features(profile, features, dx: float, errors: list[str]):
    makers = {
        "trapezoidal_hump": lambda f: profiles.trapezoidal_hump(
            f["height"], f["length"], f["ramp_length"], f["position"], dx=dx
        ),
        "sinusoidal_hump": lambda f: profiles.sinusoidal_hump(
            f["height"], f["length"], f["position"], dx=dx
        ),
        "circular_hump": lambda f: profiles.circular_hump(
            f["height"], f["length"], f["position"], dx=dx
        ),
        "plateau": lambda f: profiles.plateau(
            f["height"],
            f["plateau_length"],
            f["ramp_length"],
            f["position"],
            ramp_shape=f["ramp_shape"],
            dx=dx,
        ),
        "step": lambda f: profiles.step(
            f["height"], f["position"], ramp_length=f["ramp_length"], dx=dx
        ),
        "depression": lambda f: profiles.depression(
            f["depth"],
            f["width"],
            f["position"],
            edge_length=f["edge_length"],
            edge_shape=f["edge_shape"],
            dx=dx,
        ),
    }
    for where, feature in features:
        shape = _build(where, errors, makers[feature["type"]], feature)
        if shape is not None:
            combined = _build(where, errors, profile.__add__, shape)
            profile = combined if combined is not None else profile
    return profile


def _axle(spec: dict, position: float = 0.0) -> Axle:
    return Axle(
        position,
        spec["mass"],
        spec["suspension_stiffness"],
        spec["suspension_damping"],
        spec["tyre_stiffness"],
        spec["tyre_loss_factor"],
    )


def _build_vehicle(spec: dict) -> VehicleModel:
    model = spec["model"]
    if model == "heavy_vehicle":
        vehicle = HalfCar.heavy_vehicle(spec["centre_of_gravity"])
    elif model == "city_bus":
        vehicle = HalfCar.city_bus()
    elif model == "passenger_car":
        vehicle = HalfCar.passenger_car()
    elif model == "quarter_car":
        vehicle = QuarterCar(
            spec["sprung_mass"],
            spec["unsprung_mass"],
            spec["suspension_stiffness"],
            spec["suspension_damping"],
            spec["tyre_stiffness"],
            spec["tyre_loss_factor"],
        )
    elif model == "half_car":
        vehicle = HalfCar(
            spec["body_mass"],
            spec["pitch_inertia"],
            spec["wheelbase"],
            spec["centre_of_gravity"],
            _axle(spec["front"]),
            _axle(spec["rear"]),
        )
    else:
        axles = [_axle(a, a["position"]) for a in spec["axles"]]
        vehicle = RigidBodyVehicle(
            spec["body_mass"], spec["pitch_inertia"], spec["centre_of_gravity"], axles
        )
    if spec.get("name"):
        vehicle.name = spec["name"]
    return vehicle


def _build_runs(vehicles: list, errors: list[str]) -> list[VehicleRun]:
    runs = []
    for i, spec in enumerate(vehicles):
        vehicle = _build(f"vehicles[{i}]", errors, _build_vehicle, spec)
        if vehicle is None:
            continue
        speeds = spec["speed"] if isinstance(spec["speed"], list) else [spec["speed"]]
        for speed in speeds:
            label = f"{spec.get('name') or spec['model']} @ {speed:g} m/s"
            runs.append(VehicleRun(label, vehicle, float(speed)))
    return runs


def _build_material(spec: dict, path: str, errors: list[str]):
    from roadvib.ground import Material

    damping = {"loss_factor": spec["loss_factor"], "retardation_time": spec["retardation_time"]}
    name = spec.get("name") or ""
    by_moduli = "youngs_modulus" in spec or "poisson_ratio" in spec
    by_speeds = "shear_wave_velocity" in spec or "compression_wave_velocity" in spec
    if by_moduli == by_speeds:
        errors.append(
            f"{path}: give either youngs_modulus [Pa] and poisson_ratio, or "
            "shear_wave_velocity and compression_wave_velocity [m/s]"
        )
        return None
    if by_moduli:
        missing = [k for k in ("youngs_modulus", "poisson_ratio") if k not in spec]
        if missing:
            errors.append(f"{path}.{missing[0]}: missing (required with youngs_modulus)")
            return None
        return _build(
            path,
            errors,
            Material,
            spec["youngs_modulus"],
            spec["poisson_ratio"],
            spec["density"],
            name=name,
            **damping,
        )
    missing = [k for k in ("shear_wave_velocity", "compression_wave_velocity") if k not in spec]
    if missing:
        errors.append(f"{path}.{missing[0]}: missing (required with wave velocities)")
        return None
    return _build(
        path,
        errors,
        Material.from_velocities,
        spec["shear_wave_velocity"],
        spec["compression_wave_velocity"],
        spec["density"],
        name=name,
        **damping,
    )


def _build_propagator(ground: dict, analysis: dict, reach: float, errors: list[str]):
    """The ground model; ``reach`` [m] is the largest receiver--load distance it must answer
    (the radius of the axisymmetric model)."""
    from roadvib import ground as gr

    halfspace = _build_material(ground["halfspace"], "ground.halfspace", errors)
    layers = []
    for i, spec in enumerate(ground["layers"]):
        material = _build_material(spec, f"ground.layers[{i}]", errors)
        if material is not None:
            layers.append(
                _build(
                    f"ground.layers[{i}].thickness", errors, gr.Layer, spec["thickness"], material
                )
            )
    if halfspace is None or any(layer is None for layer in layers):
        return None
    method = ground["method"]
    if method in ("far_field", "half_space") and layers:
        errors.append(
            f"ground.layers: method {method!r} models a homogeneous half-space; remove the "
            "layers or use method = 'layered'"
        )
        return None
    if method == "far_field":
        return _build("ground", errors, gr.FarField, halfspace)
    if method == "half_space":
        return _build("ground", errors, gr.HalfSpace, halfspace)
    if method == "layered":
        return _build("ground", errors, gr.LayeredHalfSpace, layers, halfspace)
    from roadvib import fem

    if method == "fem_3d":
        # laterally uniform layers; the box is sized from the loads and receivers per run
        return _build(
            "ground", errors, fem.FEM3D, layers, halfspace, frequency_max=analysis["frequency_max"]
        )
    return _build(
        "ground",
        errors,
        fem.AxisymmetricFEM,
        layers,
        halfspace,
        frequency_max=analysis["frequency_max"],
        radius=reach,
    )


def _reach(data: dict) -> float:
    """Largest distance [m] between a receiver (or a point of the PPV-against-distance line)
    and a point of the loaded stretch that the runner propagates (receivers ±
    ``approach_length`` along the road), with a margin for the path grid."""
    analysis = data["analysis"]
    xs = np.array([r["x"] for r in data["receivers"]])
    ys = np.array([abs(r["y"]) for r in data["receivers"]])
    x_lo = xs.min() - analysis["approach_length"]
    x_hi = xs.max() + analysis["approach_length"]
    # the distance line stands at the first receiver's x
    xs = np.concatenate([xs, np.full(len(analysis["distance_line"]), xs[0])])
    ys = np.concatenate([ys, np.abs(analysis["distance_line"])])
    along = np.maximum(xs - x_lo, x_hi - xs)
    return float(np.max(np.hypot(along, ys)) * 1.01 + 1.0)


def _build_receivers(receivers: list, errors: list[str]):
    names = [r["name"] for r in receivers]
    seen = set()
    for i, name in enumerate(names):
        if name in seen:
            errors.append(f"receivers[{i}].name: duplicate receiver name {name!r}")
        seen.add(name)
    points = np.array([[r["x"], r["y"]] for r in receivers], dtype=float)
    return points, names


def from_dict(data: Mapping, source: Path | None = None) -> Scenario:
    """Validate a scenario given as a mapping and build its objects.

    Raises
    ------
    ScenarioError
        Listing every problem with its key path.
    """
    label = str(source) if source else ""
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise ScenarioError([f"schema_version: must be {SCHEMA_VERSION}, got {version!r}"], label)
    resolved, errors = validate(data, SCHEMA)
    if errors:
        raise ScenarioError(errors, label)
    base_dir = source.parent if source else Path.cwd()
    roads = _build_roads(resolved["road"], base_dir, errors)
    runs = _build_runs(resolved["vehicles"], errors)
    receivers, names = _build_receivers(resolved["receivers"], errors)
    propagator = _build_propagator(
        resolved["ground"], resolved["analysis"], _reach(resolved), errors
    )
    if errors:
        raise ScenarioError(errors, label)
    return Scenario(resolved, source, roads, runs, propagator, receivers, names)


def loads_text(text: str, source: Path | None = None) -> Scenario:
    """Parse and validate scenario TOML text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError([f"not valid TOML: {exc}"], str(source or "")) from None
    return from_dict(data, source)


def load(path) -> Scenario:
    """Read, validate and build a scenario file.

    Raises
    ------
    ScenarioError
        Listing every problem with its key path (the file's problems all at once).
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError([f"cannot read scenario: {exc}"], str(path)) from None
    return loads_text(text, path)
