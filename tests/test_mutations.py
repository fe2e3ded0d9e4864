"""tools/mutate.py's list stays in step with the source: a stale mutation is an error here too."""

from __future__ import annotations

import importlib.util
import sys

from .common import REPO


def _mutate():
    spec = importlib.util.spec_from_file_location("arcpath_tools_mutate", REPO / "tools" / "mutate.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_every_mutation_applies_exactly_once():
    mutate = _mutate()
    stale = {m.id: why for m in mutate.MUTATIONS if (why := mutate.stale_reason(m)) is not None}
    assert not stale, f"stale mutations in tools/mutate.py: {stale}"
    ids = [m.id for m in mutate.MUTATIONS]
    assert len(set(ids)) == len(ids)  # -k selects by id
    assert all(m.old != m.new and m.tests for m in mutate.MUTATIONS)


def test_a_stale_mutation_stops_the_tool_before_it_runs_anything(monkeypatch, capsys):
    mutate = _mutate()
    gone = mutate.Mutation(
        "test: gone", "planner/fleet/sipp.py", "text that is not there", "x", ("tests/test_fleet.py",)
    )
    monkeypatch.setattr(mutate, "MUTATIONS", (*mutate.MUTATIONS[:1], gone))
    monkeypatch.setattr(mutate, "run_mutation", lambda *a, **k: (_ for _ in ()).throw(AssertionError("ran")))
    monkeypatch.setattr(mutate, "_baseline", lambda *a, **k: (_ for _ in ()).throw(AssertionError("ran")))
    assert mutate.main(["-k", "test: gone"]) == 2
    err = capsys.readouterr().err
    assert "error: stale mutation 'test: gone': the text to mutate occurs 0 times in planner/fleet/sipp.py" in err
