"""The import rules of the layout (docs/architecture.md), read from the source.

scene data → planner → controllers → sim → app (``arcpath/``): a layer imports
only the layers before it, rerun lives in the recording modules alone, and no
module reaches into another's ``_``-prefixed names. Every import statement is
read, function-level ones too.
"""

from __future__ import annotations

import ast
import pathlib
import tomllib

import pytest

from .common import REPO

#: Folder in the repository → its import name.
PACKAGES = {
    "planner": "arcpath.planner",
    "controllers": "arcpath.controllers",
    "sim": "arcpath.sim",
    "scenes": "arcpath.scenes",
    "arcpath": "arcpath",
}
#: Subfolders of the app with a layer of their own (their modules are read from the folders above).
LAYER_FOLDERS = {"arcpath/interop": "arcpath.interop"}

#: What each layer may not import (prefixes of module names).
FORBIDDEN = {
    "arcpath.planner": (
        "arcpath.controllers",
        "arcpath.sim",
        "arcpath.session",
        "arcpath.demo",
        "arcpath.sweep",
        "arcpath.api",
        "arcpath.cli",
        "arcpath.commands",
        "arcpath.interop",
        "pymunk",
        "rerun",
        "matplotlib.pyplot",
    ),
    "arcpath.controllers": (
        "arcpath.sim",
        "arcpath.session",
        "arcpath.demo",
        "arcpath.sweep",
        "arcpath.api",
        "arcpath.cli",
        "arcpath.commands",
        "arcpath.interop",
        "pymunk",
        "rerun",
        "matplotlib",
    ),
    "arcpath.sim": (
        "arcpath.interop",
        "arcpath.session",
        "arcpath.demo",
        "arcpath.sweep",
        "arcpath.api",
        "arcpath.cli",
        "arcpath.commands",
    ),
    # Map and order formats: the planner only.
    "arcpath.interop": (
        "arcpath.controllers",
        "arcpath.sim",
        "arcpath.session",
        "arcpath.demo",
        "arcpath.sweep",
        "arcpath.api",
        "arcpath.cli",
        "arcpath.commands",
        "arcpath.fleet",
        "arcpath.montecarlo",
        "pymunk",
        "rerun",
        "matplotlib.pyplot",
    ),
    "arcpath.scenes": ("arcpath.planner", "arcpath.controllers", "arcpath.sim", "numpy", "pymunk", "rerun"),
}


def _modules() -> list[tuple[str, pathlib.Path]]:
    out = []
    for folder, name in PACKAGES.items():
        for path in sorted((REPO / folder).rglob("*.py")):
            rel = path.relative_to(REPO / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out.append((".".join([name, *parts]), path))
    return out


def _imports(module: str, path: pathlib.Path) -> list[tuple[int, str, list[str]]]:
    """(line, imported module, names taken from it) for every import in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.extend((node.lineno, alias.name, []) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.append((node.lineno, target, [alias.name for alias in node.names]))
    return found


def _where(path: pathlib.Path) -> str:
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


def _layer(module: str) -> str | None:
    for layer in FORBIDDEN:
        if module == layer or module.startswith(layer + "."):
            return layer
    return None


def layer_violations(modules: list[tuple[str, pathlib.Path]]) -> list[str]:
    bad = []
    for module, path in modules:
        layer = _layer(module)
        if layer is None:
            continue
        for line, target, _ in _imports(module, path):
            if any(target == f or target.startswith(f + ".") for f in FORBIDDEN[layer]):
                bad.append(f"{_where(path)}:{line}: {layer} imports {target}")
    return bad


def rerun_outside_recording(modules: list[tuple[str, pathlib.Path]]) -> list[str]:
    return [
        f"{_where(path)}:{line}: imports {target}"
        for module, path in modules
        if not module.startswith("arcpath.sim.recording")
        for line, target, _ in _imports(module, path)
        if target == "rerun" or target.startswith("rerun.")
    ]


def private_imports(modules: list[tuple[str, pathlib.Path]]) -> list[str]:
    ours = {m for m, _ in modules}
    bad = []
    for module, path in modules:
        for line, target, names in _imports(module, path):
            if target in ours and target != module:
                bad.extend(
                    f"{_where(path)}:{line}: takes {n} from {target}"
                    for n in names
                    if n.startswith("_") and not n.startswith("__")
                )
    return bad


def test_each_layer_imports_only_the_layers_before_it():
    assert layer_violations(_modules()) == []


def test_rerun_is_imported_only_by_the_recording_modules():
    assert rerun_outside_recording(_modules()) == []


def test_no_module_takes_another_modules_private_names():
    assert private_imports(_modules()) == []


@pytest.mark.parametrize(
    ("folder", "source", "rule"),
    [
        ("planner", "from arcpath.sim.run import simulate\n", layer_violations),
        ("planner", "def f():\n    import pymunk\n", layer_violations),
        ("controllers", "from ..sim import params\n", layer_violations),
        ("sim", "from arcpath.session import run_task\n", layer_violations),
        ("arcpath/interop", "from arcpath.sim.run import simulate\n", layer_violations),
        ("controllers", "import rerun as rr\n", rerun_outside_recording),
        ("sim", "from arcpath.planner.graph import _private_helper\n", private_imports),
    ],
)
def test_each_rule_catches_a_planted_violation(tmp_path, folder, source, rule):
    planted = tmp_path / "_planted_for_test.py"
    planted.write_text(source, encoding="utf-8")
    modules = [*_modules(), (f"{({**PACKAGES, **LAYER_FOLDERS})[folder]}._planted_for_test", planted)]
    assert [f for f in rule(modules) if "_planted_for_test" in f] != []


def test_every_package_folder_is_installed():
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
    installed = set(config["packages"])
    mapped = config["package-dir"]
    for folder, name in PACKAGES.items():
        assert mapped[name] == folder
        for init in (REPO / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(REPO / folder)
            assert ".".join([name, *rel.parts]) in installed, f"{init.parent} is not in [tool.setuptools] packages"
