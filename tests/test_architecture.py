"""The layout rules of docs/architecture.md, checked on the source itself.

- no import cycle among the modules of src/roadvib, imports inside functions included;
- no module over 800 lines, no function over 120 lines of code (docstring excluded), the
  numba kernel factory excepted (its kernels must be closures of one factory so that numba
  compiles them against the same stencil constants);
- no private name (``_foo``) imported from another roadvib module (the private helper
  module ``roadvib._checks`` is the package's own, imported whole);
- every ``__all__`` lists names that exist;
- ``import roadvib`` gives the submodules lazily;
- the top level shows the pipeline: at most 12 modules beside the packages, none named with
  a sibling package's prefix (``scenario_*``), every entry in one documented layer, and no
  layer importing a higher one (generation < propagation < reception < the rough road's
  spectra < scenario < results and report < runner < preflight, sweeps, designer < cli).
"""

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "roadvib"
MAX_MODULE_LINES = 800
MAX_FUNCTION_LINES = 120
#: Functions allowed to be longer, with the reason.
LONG_FUNCTIONS_ALLOWED = {
    # numba kernels are closures of one factory (shared stencil constants, one compile)
    ("roadvib.fem.box3d.hexcore", "_make_soa_kernels"),
}


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(SRC).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        yield name, path, ast.parse(path.read_text())


MODULES = {name: (path, tree) for name, path, tree in _modules()}


def _type_only(tree) -> set[int]:
    """The ids of the import nodes under ``if TYPE_CHECKING:`` (read by the type checker
    only, never run)."""
    return {
        id(sub)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and ast.unparse(node.test).endswith("TYPE_CHECKING")
        for stmt in node.body
        for sub in ast.walk(stmt)
    }


def _imported(name: str, tree, runtime_only: bool = False) -> set[str]:
    """The roadvib modules that module ``name`` imports (anywhere in its body; with
    ``runtime_only``, leaving out the imports for the type checker)."""
    package = name if MODULES[name][0].name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    skipped = _type_only(tree) if runtime_only else set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("roadvib"))
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1])
                base = f"{base}.{node.module}" if node.module else base
            if not base.startswith("roadvib"):
                continue
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                out.add(sub if sub in MODULES else base)
    return {m for m in out if m in MODULES and m != name}


def _parents(name: str) -> set[str]:
    parts = name.split(".")
    return {".".join(parts[:k]) for k in range(1, len(parts))}


def test_no_import_cycles():
    # A package importing its own submodules (``__init__`` re-exports) is not a cycle; an
    # edge back from a submodule to its package's __init__ would be. An import for the type
    # checker only (``if TYPE_CHECKING:``, the loader's Draft in scenario.roads and
    # scenario.checks) never runs: it makes no cycle.
    graph = {name: _imported(name, tree, runtime_only=True) for name, (_, tree) in MODULES.items()}
    for name, targets in graph.items():
        graph[name] = {t for t in targets if t not in _parents(name)}
    cycles = []
    state = {}

    def visit(node, stack):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join([*stack[stack.index(nxt) :], nxt]))
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [])
    assert not cycles, cycles


def test_module_and_function_size():
    too_long = []
    for name, (path, tree) in MODULES.items():
        n = len(path.read_text().splitlines())
        if n > MAX_MODULE_LINES:
            too_long.append(f"{name}: {n} lines")
        for node in ast.walk(tree):
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            doc = 0
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                doc = first.end_lineno - first.lineno + 1
            lines = node.end_lineno - node.lineno + 1 - doc
            if lines > MAX_FUNCTION_LINES and (name, node.name) not in LONG_FUNCTIONS_ALLOWED:
                too_long.append(f"{name}.{node.name}: {lines} lines")
    assert not too_long, too_long


def test_no_private_names_imported_across_modules():
    found = []
    for name, (_, tree) in MODULES.items():
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("roadvib"):
                for alias in node.names:
                    whole_module = f"{node.module}.{alias.name}" in MODULES  # roadvib._checks
                    if alias.name.startswith("_") and not whole_module:
                        if alias.name != "__version__":
                            found.append(f"{name}: from {node.module} import {alias.name}")
    assert not found, found


@pytest.mark.parametrize("name", sorted(MODULES))
def test_all_is_true(name):
    module = importlib.import_module(name)
    missing = [n for n in getattr(module, "__all__", []) if not hasattr(module, n)]
    assert not missing, missing


def test_import_roadvib_gives_submodules_lazily():
    code = (
        "import sys, roadvib\n"
        "assert 'roadvib.fem' not in sys.modules\n"
        "print(roadvib.metrics.ppv.__name__, roadvib.reception.metrics.ppv.__name__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ppv ppv"


def test_graph_sees_the_package():
    # the checks above mean something only if the graph holds the real edges
    edges = _imported(
        "roadvib.fem.axisymmetric.propagator", MODULES["roadvib.fem.axisymmetric.propagator"][1]
    )
    assert "roadvib.fem.integrate" in edges
    assert "roadvib.ground.base" in edges


def test_3d_model_does_not_import_the_axisymmetric_one():
    for name, (_, tree) in MODULES.items():
        if name.startswith("roadvib.fem.box3d"):
            edges = _imported(name, tree)
            assert not any(e.startswith("roadvib.fem.axisymmetric") for e in edges), name


#: The layers of the top level, lowest first (``docs/architecture.md``). The three phases are
#: the generation set, the propagation packages and the reception package; ``motion`` is the
#: type that crosses from propagation to reception.
LAYERS = (
    ("utilities", {"_checks", "atomic", "interop", "machine", "progress", "roadvib"}),
    ("generation", {"profiles", "road", "vehicles", "loads"}),
    ("propagation", {"motion", "ground", "fem"}),
    ("reception", {"reception"}),
    ("rough roads as spectra", {"stochastic"}),
    ("scenario", {"scenario"}),
    ("output", {"results", "report"}),
    ("orchestration", {"runner"}),
    ("on the runner", {"preflight", "cost", "sweep", "design", "calibration"}),
    ("command", {"cli"}),
)
MAX_TOP_LEVEL_MODULES = 12


def _top_level():
    modules = sorted(p.stem for p in PACKAGE.glob("*.py"))
    packages = sorted(p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file())
    return modules, packages


def _layer_of(module: str) -> int:
    parts = module.split(".")
    entry = parts[1] if len(parts) > 1 else "roadvib"
    for rank, (_, members) in enumerate(LAYERS):
        if entry in members:
            return rank
    raise AssertionError(f"{entry} is in no layer of LAYERS (docs/architecture.md)")


def test_top_level_shows_the_pipeline():
    modules, packages = _top_level()
    assert len(modules) <= MAX_TOP_LEVEL_MODULES, modules
    prefixed = [m for m in modules for p in packages if m.startswith(f"{p}_")]
    assert not prefixed, prefixed
    data = {"data"}  # the package data (tables, presets, the template), no code
    listed = set().union(*(members for _, members in LAYERS))
    unlisted = sorted({m for m in modules if m != "__init__"} | (set(packages) - data))
    assert not [e for e in unlisted if e not in listed], unlisted
    assert not [e for e in listed - {"roadvib"} if e not in modules and e not in packages]


def test_reception_is_one_package():
    _, packages = _top_level()
    assert "reception" in packages
    for name in ("signals", "weighting", "metrics", "standards", "assessment", "exposure"):
        assert f"roadvib.reception.{name}" in MODULES, name
    assert "roadvib.reception.building" in MODULES


def test_no_layer_imports_a_higher_one():
    upward = []
    for name, (_, tree) in MODULES.items():
        for target in _imported(name, tree):
            if _layer_of(target) > _layer_of(name):
                upward.append(f"{name} -> {target}")
    assert not upward, upward


def test_layer_rule_sees_an_upward_import():
    # the rule above means something only if it would flag a real upward edge
    assert _layer_of("roadvib.reception.metrics") < _layer_of("roadvib.runner")
    assert _layer_of("roadvib.profiles") < _layer_of("roadvib.ground.site")
