"""Imports run one way: every module imports only from its own layer or the layers below.

The layers, from the bottom: geometry and the other plain modules; the robot; tasks; tools;
environments; skills (plans, demonstrations, DMPs); corrections (matrix, oracle, teachers);
learners; baselines; apps, datasets and provenance; the grid; the studies and perf.  Every
``import`` and ``from ... import`` of the package's own modules is read from the source (in
functions too), so a lazy import cannot hide an upward one.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = {
    "tooltransfer_env": ROOT / "tooltransfer_env",
    "tooltransfer_env.baselines": ROOT / "baselines",
    "tooltransfer_env.benchmarks": ROOT / "benchmarks",
    "tooltransfer_env.models": ROOT / "models",
}
LAYERS = (
    (
        "tooltransfer_env.geometry",
        "tooltransfer_env.validation",
        "tooltransfer_env.cache",
        "tooltransfer_env.models",
        "tooltransfer_env.assets",
    ),
    ("tooltransfer_env.robot",),
    ("tooltransfer_env.tasks",),
    ("tooltransfer_env.tools",),
    ("tooltransfer_env.envs",),
    ("tooltransfer_env",),  # the package itself: importing it registers the environments
    ("tooltransfer_env.skills",),
    ("tooltransfer_env.corrections",),
    ("tooltransfer_env.learners",),
    ("tooltransfer_env.baselines",),
    ("tooltransfer_env.apps", "tooltransfer_env.datasets", "tooltransfer_env.provenance"),
    ("tooltransfer_env.benchmarks.grid",),
    (
        "tooltransfer_env.benchmarks.studies",
        "tooltransfer_env.benchmarks.perf",
        "tooltransfer_env.benchmarks",
    ),
)


def module_name(path: Path) -> str:
    for package, folder in sorted(FOLDERS.items(), key=lambda item: -len(str(item[1]))):
        if folder in path.parents:
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            return ".".join([package, *parts])
    raise AssertionError(path)


MODULES = {
    module_name(path): path
    for folder in FOLDERS.values()
    for path in folder.rglob("*.py")
    if "build" not in path.relative_to(ROOT).parts
}


def layer(module: str) -> int:
    """The layer of ``module``: its longest matching prefix in :data:`LAYERS`."""
    best = (-1, -1)
    for rank, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if module == prefix or module.startswith(prefix + "."):
                best = max(best, (len(prefix), rank))
    assert best[1] >= 0, f"{module} is in no layer"
    return best[1]


def imported(module: str) -> set[str]:
    """The package's own modules that ``module`` imports (``from P import m`` counts as P.m)."""
    tree = ast.parse(MODULES[module].read_text())
    package = module if MODULES[module].name == "__init__.py" else module.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parent, *([base] if base else [])])
            names = {f"{base}.{alias.name}" for alias in node.names}
            submodules = {name for name in names if name in MODULES}
            found |= submodules or {base}
    return {name for name in found if name in MODULES and name != module}


@pytest.mark.parametrize("module", sorted(MODULES))
def test_a_module_imports_nothing_from_a_higher_layer(module):
    upward = sorted(name for name in imported(module) if layer(name) > layer(module))
    assert not upward, f"{module} (layer {layer(module)}) imports from above: {upward}"


def test_no_two_modules_import_each_other_through_a_cycle():
    graph = {module: imported(module) for module in MODULES}
    cycles = []
    for start in graph:
        stack, seen = [(start, (start,))], set()
        while stack:
            node, path = stack.pop()
            for nxt in graph[node]:
                if nxt == start:
                    cycles.append(path)
                elif nxt not in seen:
                    seen.add(nxt)
                    stack.append((nxt, (*path, nxt)))
    assert not cycles, f"import cycles: {sorted(set(min(c) for c in cycles))}"


def test_the_layer_check_sees_an_upward_import():
    assert layer("tooltransfer_env.tasks.base") < layer("tooltransfer_env.skills.plan")
    assert "tooltransfer_env.tasks.base" in imported("tooltransfer_env.skills.plan")
