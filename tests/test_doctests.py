"""The examples in the docstrings run, and give what they show."""

from __future__ import annotations

import doctest
import importlib
import pathlib

import pytest

from .common import REPO

#: Folder in the repository → its import name.
_PACKAGES = {
    "planner": "arcpath.planner",
    "controllers": "arcpath.controllers",
    "sim": "arcpath.sim",
    "arcpath": "arcpath",
}


def _modules_with_examples() -> list[str]:
    names = []
    for folder, package in _PACKAGES.items():
        for path in sorted((REPO / folder).rglob("*.py")):
            if ">>> " in path.read_text(encoding="utf-8"):
                rel = path.relative_to(REPO / folder).with_suffix("")
                names.append(".".join([package, *(p for p in rel.parts if p != "__init__")]))
    return names


def test_there_are_examples_to_run():
    assert len(_modules_with_examples()) >= 5


@pytest.mark.parametrize("name", _modules_with_examples())
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS, report=False)
    assert result.attempted > 0 and result.failed == 0, f"{result.failed} of {result.attempted} examples failed"


def test_a_wrong_example_fails(tmp_path, monkeypatch):
    module = tmp_path / "wrong_example.py"
    module.write_text('def f():\n    """\n    >>> 1 + 1\n    3\n    """\n', encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    result = doctest.testmod(importlib.import_module("wrong_example"), report=False)
    assert (result.attempted, result.failed) == (1, 1)
    assert pathlib.Path(module).exists()
