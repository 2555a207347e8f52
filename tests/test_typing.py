"""Typing (issue 28, section 4): the checked modules' public API is annotated, mypy --strict
runs in ``make test``, and the bugs the type checker found stay fixed.

``make typecheck`` runs mypy on the modules listed in pyproject.toml's ``[tool.mypy]``
``files`` (docs/python.md, "Typing"); these tests check what mypy alone would not: that the
list, the Makefile and the annotations say what the docs promise.
"""

import ast
import dataclasses
import importlib
import inspect
import json
import re
import tomllib
import types
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]

#: Modules other work rewrites: out of the checked list until they are annotated
#: (docs/python.md, "Typing").
UNCHECKED = ("roadvib.fem.box3d",)


def _checked_modules() -> list[str]:
    """The import names of the modules mypy checks ([tool.mypy] files)."""
    names = []
    for entry in CONFIG["files"]:
        path = ROOT / entry
        paths = sorted(path.rglob("*.py")) if path.is_dir() else [path]
        for p in paths:
            parts = p.relative_to(SRC).with_suffix("").parts
            names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


CHECKED = _checked_modules()


def _public_callables(module: types.ModuleType):
    """(qualified name, function) of the module's own public functions, and of the public
    methods and properties of its own public classes."""
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if attr.startswith("_") and attr != "__init__":
                    continue
                if isinstance(member, property):
                    member = member.fget
                elif isinstance(member, classmethod | staticmethod):
                    member = member.__func__
                if inspect.isfunction(member) and member.__module__ == module.__name__:
                    yield f"{name}.{attr}", member


def test_the_checked_list_names_existing_modules_and_leaves_out_the_unchecked():
    assert CONFIG["strict"] is True
    for entry in CONFIG["files"]:
        assert (ROOT / entry).exists(), entry
    assert len(CHECKED) >= 40
    for name in CHECKED:
        assert not name.startswith(UNCHECKED), name
    # the core of the public API is in it
    for name in ("roadvib.loads", "roadvib.motion", "roadvib.ground.layered", "roadvib.cost"):
        assert name in CHECKED
    # every module of the hump designer, the scenario file, the stochastic road and the
    # calibration
    for package in ("design", "scenario", "stochastic", "calibration"):
        for path in sorted((SRC / "roadvib" / package).glob("*.py")):
            name = (
                f"roadvib.{package}"
                if path.stem == "__init__"
                else f"roadvib.{package}.{path.stem}"
            )
            assert name in CHECKED, name


def test_make_test_runs_the_type_checker():
    makefile = (ROOT / "Makefile").read_text()
    test_rule = re.search(r"^test:(.*)$", makefile, flags=re.M)
    assert test_rule is not None and "typecheck" in test_rule.group(1).split()
    recipe = re.search(r"^typecheck:.*\n\t(.*)$", makefile, flags=re.M)
    assert recipe is not None and recipe.group(1).endswith("-m mypy")
    # the tested version of mypy is locked with the rest
    constraints = (ROOT / "requirements" / "constraints.txt").read_text()
    assert re.search(r"^mypy==\d", constraints, flags=re.M)


@pytest.mark.parametrize("module_name", CHECKED)
def test_every_public_function_of_a_checked_module_is_annotated(module_name):
    module = importlib.import_module(module_name)
    missing = []
    for name, func in _public_callables(module):
        sig = inspect.signature(func)
        for p in sig.parameters.values():
            if p.name not in ("self", "cls") and p.annotation is inspect.Parameter.empty:
                missing.append(f"{name}({p.name})")
        if name.split(".")[-1] != "__init__" and sig.return_annotation is inspect.Signature.empty:
            missing.append(f"{name} -> ?")
    assert not missing, f"{module_name}: not annotated: {missing}"


def test_the_annotation_check_sees_a_missing_annotation():
    # the check above can fail: a module with an unannotated function is caught
    fake = types.ModuleType("fake")

    def unannotated(x, y: int = 0):
        return x

    unannotated.__module__ = "fake"
    fake.unannotated = unannotated
    (name, func), *_ = _public_callables(fake)
    sig = inspect.signature(func)
    assert name == "unannotated"
    assert sig.parameters["x"].annotation is inspect.Parameter.empty
    assert sig.return_annotation is inspect.Signature.empty


# -- the bugs mypy found -------------------------------------------------------------------


def test_a_weighting_with_half_an_upward_step_is_refused_by_name():
    from roadvib.reception.weighting import WeightingParameters, weighting_response

    half = WeightingParameters("half", 0.4, 100.0, 16.0, 16.0, 0.55, f5=2.5, q5=0.9)
    with pytest.raises(ValueError, match=r"f5 \[Hz\], q5 \[-\], f6 \[Hz\] and q6 \[-\]"):
        weighting_response(half, [1.0, 10.0])
    # the whole step still works: Wb's parameters given by hand give Wb (whose magnitudes
    # tests/validation/test_weightings.py checks against the tables), bit for bit
    whole = WeightingParameters(
        "Wb-like", 0.4, 100.0, 16.0, 16.0, 0.55, f5=2.5, q5=0.9, f6=4.0, q6=0.95, gain=1.024
    )
    f = np.array([0.5, 4.0, 16.0, 80.0])
    np.testing.assert_array_equal(weighting_response(whole, f), weighting_response("Wb", f))


def test_trl_coefficients_from_any_mapping():
    from roadvib.reception.empirical import load_trl_coefficients

    table = {
        "hump": {
            "type_factor": 1.0,
            "soil_factor": 0.5,
            "distance_exponent": -1.2,
            "source": "a test",
        }
    }
    # a read-only mapping (not a dict) was taken for a path: "file not found"
    sets = load_trl_coefficients(types.MappingProxyType(table))
    assert sets["hump"].distance_exponent == -1.2
    assert load_trl_coefficients(table) == sets


def test_a_saved_file_whose_object_is_not_the_type_it_names_is_refused(tmp_path):
    from roadvib.motion import GroundMotion
    from roadvib.profiles import Profile

    path = Profile(np.array([0.0, 1.0, 2.0]), np.zeros(3)).save(tmp_path / "p.npz")
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    header = json.loads(str(arrays.pop("header")))
    header["type"] = "roadvib.motion:GroundMotion"  # a damaged file: says one, holds another
    damaged = tmp_path / "damaged.npz"
    np.savez(damaged, header=np.array(json.dumps(header)), **arrays)
    with pytest.raises(ValueError, match="does not hold a GroundMotion"):
        GroundMotion.load(damaged)
    assert isinstance(Profile.load(path), Profile)


def test_passage_statistics_without_draws_give_no_draws_to_the_receiver_metrics():
    from roadvib.stochastic import PassageStatistics

    # the draws are optional (None: no laws, as a deterministic passage, which
    # reception.exposure.law_of reads as the one value); receiver_metrics took the log of
    # None (a TypeError) instead of passing it on
    n_rec, nominal = 2, np.array([4.0, 8.0, 16.0])
    band = {"duration_s": 2.0, "band_nominal_hz": nominal, "mean": np.full(3, 2e-8)}
    frequency = np.array([0.5, 1.0, 2.0, 4.0])
    stats = PassageStatistics(
        mean=None,
        velocity_std=np.zeros((n_rec, 5)),
        frequency=frequency,
        velocity_esd=np.array([[9.0, 1.0, 3.0, 2.0], [9.0, 1.0, 2.0, 5.0]]),
        esd_p05=np.zeros((n_rec, 4)),
        esd_p95=np.zeros((n_rec, 4)),
        bands=[band, band],
        ppv=[{"mean": 1e-4}, {"mean": 2e-4}],
        peak_displacement=np.zeros(n_rec),
        wm_event_maximum=np.full(n_rec, 1e-3),
        vdv_wb=np.zeros(n_rec),
        fta_peak_rms=np.full(n_rec, 25.4e-6),
    )
    m = stats.receiver_metrics()
    assert m["fta_level_draws_vdb"] is None and m["wm_event_maximum_draws_m_s2"] is None
    # the peak from 1 Hz (the 0.5 Hz bin is larger), by hand: 2 Hz and 4 Hz
    np.testing.assert_array_equal(m["dominant_frequency_hz"], [2.0, 4.0])
    # band mean square 2e-8 m²/s over 2 s: 1e-8 m²/s², 1e-4 m/s; 1 in/s = 0.0254 m/s ref 1e-6
    np.testing.assert_allclose(m["band_velocity_m_s"], 1e-4, rtol=1e-12)
    np.testing.assert_allclose(m["fta_level_vdb"], 20 * np.log10(25.4e-6 / 25.4e-9), rtol=1e-9)
    # with draws, the levels of the draws as before
    drawn = dataclasses.replace(stats, fta_peak_rms_draws=np.full((n_rec, 3), 25.4e-6))
    np.testing.assert_allclose(drawn.receiver_metrics()["fta_level_draws_vdb"], 60.0, rtol=1e-9)


def test_the_worst_ppv_of_a_hump_known_legal_is_refused_for_an_illegal_one():
    from roadvib.design import summary

    # the report and the build sentence read the worst PPV of the chosen design and of
    # legal baselines: worst_ppv is None for an illegal hump, legal_worst_ppv says so
    legal = {"family": "sinusoidal", "vibration": {"ppv_m_s": [[1e-3, 4e-3], [2e-3, 3e-3]]}}
    legal["vibration"]["runs"] = ["bus", "truck"]
    worst = summary.legal_worst_ppv(legal)
    assert worst == summary.worst_ppv(legal)
    assert (worst["ppv_m_s"], worst["run"], worst["receiver"]) == (4e-3, "bus", 1)
    illegal = {"family": "sinusoidal", "vibration": None}
    assert summary.worst_ppv(illegal) is None
    with pytest.raises(ValueError, match="illegal hump has no worst PPV"):
        summary.legal_worst_ppv(illegal)


def test_the_drawing_of_a_design_without_a_chosen_hump_says_so():
    from roadvib.design import figures

    # summary.chosen is None without a feasible candidate: the drawing indexed None
    with pytest.raises(ValueError, match="no chosen design to draw"):
        figures.drawing(None, {"best": None, "candidates": []})


@pytest.mark.slow
def test_mypy_strict_passes_on_the_checked_modules():
    from mypy import api

    stdout, stderr, status = api.run(["--config-file", str(ROOT / "pyproject.toml")])
    assert status == 0, stdout + stderr


def test_the_checkers_init_of_moving_loads_matches_its_fields():
    # MovingLoads declares its stored types as fields and gives the type checker its
    # inputs in an __init__ under TYPE_CHECKING: that signature must stay the dataclass's
    from roadvib.loads import MovingLoads

    tree = ast.parse((SRC / "roadvib" / "loads.py").read_text())
    (cls,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "MovingLoads"]
    (guard,) = [n for n in cls.body if isinstance(n, ast.If)]
    assert ast.unparse(guard.test) == "TYPE_CHECKING"
    (init,) = guard.body
    params = [a.arg for a in init.args.args[1:]]
    fields = [f.name for f in dataclasses.fields(MovingLoads) if f.init]
    assert params == fields
    runtime = inspect.signature(MovingLoads)
    defaults = init.args.defaults
    for name, default in zip(params[len(params) - len(defaults) :], defaults, strict=True):
        given = runtime.parameters[name].default
        if isinstance(default, ast.Constant) and default.value is not Ellipsis:
            assert given == default.value, name
