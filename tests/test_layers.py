"""The import graph of the three packages (an AST walk, imports inside functions included) has no circle, and no module
imports from a layer above its own (the layers of ``docs/architecture.md``)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("confcheck", "legged_manip", "rsl_rl_ext")

LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("checks", ("confcheck",)),
    ("learner", ("rsl_rl_ext", "rsl_rl_ext.*")),
    ("base", ("legged_manip", "legged_manip.funcref", "legged_manip.math_utils", "legged_manip.robot",
              "legged_manip.obs_layout", "legged_manip.cli")),
    ("deploy runtime", ("legged_manip.deploy", "legged_manip.deploy.*")),
    ("simulation", ("legged_manip.sim", "legged_manip.sim.*")),
    ("task", ("legged_manip.envs", "legged_manip.envs.*", "legged_manip.tasks", "legged_manip.tasks.*")),
    ("workflows", ("legged_manip.*",)),
)
"""Bottom to top. A module belongs to the layer that names it, exactly or by the longest ``package.*`` pattern
(``legged_manip.*``: every module no other layer claims); it may import from its own layer and the ones below."""


def module_files() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the packages."""
    mods = {}
    for pkg in PACKAGES:
        for path in sorted((REPO / pkg).rglob("*.py")):
            parts = list(path.relative_to(REPO).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            mods[".".join(parts)] = path
    return mods


def _owner(name: str, mods: dict[str, Path]) -> str | None:
    """The project module that an imported name lives in (``a.b.c`` -> ``a.b`` when ``c`` is not a module)."""
    while name:
        if name in mods:
            return name
        name = name.rpartition(".")[0]
    return None


def import_graph(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the project modules it imports anywhere in its file (module level or inside functions)."""
    graph = {}
    for mod, path in mods.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        targets = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parts = package.split(".")
                    base = ".".join(parts[:len(parts) - node.level + 1] + ([node.module] if node.module else []))
                names = [f"{base}.{a.name}" for a in node.names]
            else:
                continue
            for name in names:
                owner = _owner(name, mods)
                if owner is not None and owner != mod:
                    targets.add(owner)
        graph[mod] = targets
    return graph


def layer_of(mod: str) -> int:
    """Index in :data:`LAYERS` of the layer that ``mod`` belongs to."""
    best, rank = -1, None
    for i, (_, names) in enumerate(LAYERS):
        for name in names:
            if name.endswith(".*"):
                match, length = mod.startswith(name[:-1]), len(name)
            else:
                match, length = mod == name, 10**6
            if match and length > best:
                best, rank = length, i
    assert rank is not None, f"{mod} is in no layer"
    return rank


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_graph_walk_sees_imports_inside_functions_and_relative_ones(tmp_path: Path) -> None:
    """A two-module circle held by a function-level import, and a relative import, are found."""
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "a.py").write_text("from pkg.b import g\n")
    (tmp_path / "pkg" / "b.py").write_text("def g():\n    from . import a\n    return a\n")
    mods = {"pkg": tmp_path / "pkg" / "__init__.py", "pkg.a": tmp_path / "pkg" / "a.py",
            "pkg.b": tmp_path / "pkg" / "b.py"}
    graph = import_graph(mods)
    assert graph == {"pkg": set(), "pkg.a": {"pkg.b"}, "pkg.b": {"pkg.a"}}
    assert cycles(graph) == [["pkg.a", "pkg.b"]]


def test_layers_are_assigned_by_the_longest_name() -> None:
    """Modules land in the documented layers."""
    names = [name for name, _ in LAYERS]
    assert names[layer_of("confcheck")] == "checks"
    assert names[layer_of("rsl_rl_ext.algorithm")] == "learner"
    assert names[layer_of("legged_manip")] == "base"
    assert names[layer_of("legged_manip.robot")] == "base"
    assert names[layer_of("legged_manip.deploy.runtime")] == "deploy runtime"
    assert names[layer_of("legged_manip.deploy.bench")] == "deploy runtime"
    assert names[layer_of("legged_manip.sim2sim.run")] == "workflows"
    assert names[layer_of("legged_manip.sim.simulator")] == "simulation"
    assert names[layer_of("legged_manip.tasks.registry")] == "task"
    assert names[layer_of("legged_manip.train")] == "workflows"


def test_no_import_circle() -> None:
    """No set of modules imports each other in a circle, whether at module level or inside functions."""
    assert cycles(import_graph(module_files())) == []


def test_no_import_from_a_higher_layer() -> None:
    """Every import points to the module's own layer or one below it."""
    names = [name for name, _ in LAYERS]
    graph = import_graph(module_files())
    upward = sorted(f"{m} ({names[layer_of(m)]}) -> {t} ({names[layer_of(t)]})"
                    for m, targets in graph.items() for t in targets if layer_of(t) > layer_of(m))
    assert upward == []


@pytest.mark.parametrize("package", PACKAGES)
def test_every_module_is_seen(package: str) -> None:
    """The walk covers the package (its files parse, and each belongs to a layer)."""
    mods = [m for m in module_files() if m.split(".")[0] == package]
    assert len(mods) >= (1 if package == "confcheck" else 10)
    for mod in mods:
        layer_of(mod)


def test_the_configs_load_without_torch_or_the_simulator() -> None:
    """The config schemas, the task factories' configs and the validation load no torch, rsl-rl or Warp: the
    learner's package loads its modules on first use."""
    import json
    import subprocess
    import sys

    code = ("import json, sys\n"
            "import legged_manip.envs.config, legged_manip.sim.config, rsl_rl_ext.config, confcheck\n"
            "print(json.dumps(sorted(m for m in ('torch', 'rsl_rl', 'warp', 'newton') if m in sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120,
                         check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
