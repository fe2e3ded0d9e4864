"""Seeded Monte Carlo of one task under disturbances, and the figures a safety engineer asks for.

:func:`monte_carlo_cases` makes ``runs`` sweep cases of one task, each with
the same :class:`~arcpath.sim.disturb.Disturbance` under its own seed (drawn
from one master seed, so the whole set is reproducible); they run through the
sweep's executor (:func:`arcpath.sweep.run_sweep`: this process, a local
pool or a Dask scheduler) and :func:`robustness` condenses the rows:

``runs``                the number of runs
``clean``               the fraction of runs that reached the goal cleanly
``min_clearance``       ``worst``: the least clearance (u) of any run;
                        ``p01``: the 1st percentile of the runs' least clearances
``max_tracking_error``  the largest cross-track error (u) of any run
``rollovers``           how many runs rolled over (at least once)
``collisions``          how many runs collided (at least once)

plus ``errors`` (runs that did not run: no path, a crash), ``error_reasons``
(why they did not run, with counts) and the disturbance and seed. The monitors judge the body's true state, never the
noisy pose the controller sees.

With random walkers on the floor (``simulate --walkers N``), :func:`walker_cases`
makes the runs (each with its own walkers, drawn by :func:`sim.walkers.random_walkers`
under its seed) and :func:`walker_figures` condenses them against the same
task without walkers (the baseline run, same sensor):

``runs``              the number of runs
``clean``             the fraction of clean runs: goal reached, no collision,
                      rollover, overspeed or clearance violation, and no
                      contact with a walker while the robot moved
``mover_contacts``    contacts with a walker that began while the robot moved,
                      over all runs; ``runs_with_mover_contacts`` how many runs had one
``contacts_at_rest``  contacts that began while it stood (a walker walking into it)
``min_mover_gap``     ``worst``: the least surface gap (u) to a walker of any run
``replans``           new paths planned while driving, over all runs; ``replan_attempts``
                      every planning while driving (those that found no path too)
``replan_ms``         ``p50``, ``p99``, ``max``: the wall-clock latency (ms) of every planning
                      while driving (those that found no path too), pooled (None without any)
``stops``             protective stops, over all runs
``blocked``           runs that ended with the way shut
``time_lost``         ``median``, ``p95``, ``max``: run time minus the baseline's (s),
                      over the runs that reached the goal; ``baseline`` its time (s)
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict
from typing import Any

import numpy as np

from arcpath.sim.disturb import Disturbance
from arcpath.sweep.cases import Case

__all__ = [
    "monte_carlo_cases",
    "robustness",
    "robustness_lines",
    "run_seeds",
    "walker_cases",
    "walker_figures",
    "walker_lines",
]


def run_seeds(seed: int, runs: int) -> list[int]:
    """The ``runs`` per-run seeds drawn from the master ``seed`` (reproducible, distinct)."""
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"runs must be an integer >= 1, got {runs!r}")
    state = np.random.SeedSequence(seed).generate_state(runs, dtype=np.uint32)
    return [int(s) for s in state]


def monte_carlo_cases(
    scene: str,
    route: Sequence[str],
    disturbance: Disturbance,
    runs: int,
    seed: int,
    *,
    objective: str = "length",
    scene_text: str | None = None,
    pursuit: Mapping[str, Any] | None = None,
    robot: Mapping[str, Any] | None = None,
    sim: Mapping[str, Any] | None = None,
) -> list[Case]:
    """``runs`` cases of one task (scene file ``scene``, ``route``, ``objective``),
    disturbed by ``disturbance`` under the seeds :func:`run_seeds` draws from ``seed``."""
    base = {k: v for k, v in asdict(disturbance).items() if k != "seed"}
    return [
        Case(
            scene,
            tuple(route),
            objective,
            dict(pursuit or {}),
            dict(robot or {}),
            dict(sim or {}),
            id=f"run {k + 1}",
            scene_text=scene_text,
            disturb={**base, "seed": s},
        )
        for k, s in enumerate(run_seeds(seed, runs))
    ]


def robustness(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The safety figures of a Monte Carlo's rows (see the module docstring).

    Runs that did not run count as not clean; their clearance and tracking
    figures are unknown and left out of ``min_clearance`` and
    ``max_tracking_error`` (None when no run ran).
    """
    ran, counts = _ran(rows)
    clear = np.array([r["min_clearance"] for r in ran if r["min_clearance"] is not None], dtype=float)
    errors = np.array([r["max_tracking_error"] for r in ran if r["max_tracking_error"] is not None], dtype=float)
    return {
        **counts,
        "min_clearance": {
            "worst": float(clear.min()) if clear.size else None,
            "p01": float(np.percentile(clear, 1.0)) if clear.size else None,
        },
        "max_tracking_error": float(errors.max()) if errors.size else None,
        "rollovers": sum(1 for r in ran if r["rollovers"]),
        "collisions": sum(1 for r in ran if r["collisions"]),
    }


def _ran(rows: Sequence[Mapping[str, Any]]) -> tuple[list[Mapping[str, Any]], dict[str, Any]]:
    """The rows that ran, and the counts every Monte Carlo reports: ``runs``,
    ``clean`` (the fraction of all runs; one that did not run is not clean),
    ``errors`` (runs that did not run) and ``error_reasons``."""
    ran = [r for r in rows if r["status"] == "ok"]
    n = len(rows)
    return ran, {
        "runs": n,
        "clean": (sum(1 for r in ran if r["clean"]) / n) if n else 0.0,
        "errors": n - len(ran),
        "error_reasons": _reasons(r for r in rows if r["status"] != "ok"),
    }


def _not_run_lines(figures: Mapping[str, Any]) -> list[str]:
    """The line on runs that did not run, if any."""
    if not figures.get("errors"):
        return []
    why = "; ".join(f"{k} x {reason}" for reason, k in figures.get("error_reasons") or [])
    return [f"  runs that did not run: {figures['errors']} ({why or 'no reason recorded'})"]


def _reasons(failed: Iterable[Mapping[str, Any]]) -> list[list[Any]]:
    """Why runs did not run: ``[reason, count]`` pairs, most frequent first
    (``reason`` is ``"ErrorType: message"``; a row without either says so)."""
    counts = Counter(f"{r.get('error_type') or 'error'}: {r.get('error') or 'no reason recorded'}" for r in failed)
    return [[reason, k] for reason, k in counts.most_common()]


def _u(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3f} u"


def robustness_lines(figures: Mapping[str, Any], required_clearance: float | None = None) -> list[str]:
    """The figures as the few lines ``arcpath simulate --runs`` prints."""
    n = figures["runs"]
    clean = figures["clean"]
    need = "" if required_clearance is None else f" (required {required_clearance:g} u)"
    lines = [
        f"  runs: {n}, clean: {round(clean * n)} ({100.0 * clean:.1f} %)",
        f"  min clearance: worst {_u(figures['min_clearance']['worst'])}, "
        f"1st percentile {_u(figures['min_clearance']['p01'])}{need}",
        f"  max tracking error: {_u(figures['max_tracking_error'])}",
        f"  runs with a rollover: {figures['rollovers']}, with a collision: {figures['collisions']}",
    ]
    return lines + _not_run_lines(figures)


def walker_cases(
    scene: str,
    route: Sequence[str],
    walkers: int,
    runs: int,
    seed: int,
    *,
    objective: str = "length",
    scene_text: str | None = None,
    pursuit: Mapping[str, Any] | None = None,
    robot: Mapping[str, Any] | None = None,
    sim: Mapping[str, Any] | None = None,
    disturbance: Disturbance | None = None,
) -> list[Case]:
    """The baseline case (id ``baseline``: the task with no walker, the same
    sensor) and ``runs`` cases of one task each with ``walkers`` random
    walkers drawn under the seeds :func:`run_seeds` draws from ``seed``
    (the disturbance, if any, under the same seeds)."""
    base = {k: v for k, v in asdict(disturbance).items() if k != "seed"} if disturbance is not None else None

    def case(case_id: str, count: int, s: int) -> Case:
        return Case(
            scene,
            tuple(route),
            objective,
            dict(pursuit or {}),
            dict(robot or {}),
            dict(sim or {}),
            id=case_id,
            scene_text=scene_text,
            disturb={**base, "seed": s} if base is not None else {},
            walkers={"count": count, "seed": s},
        )

    seeds = run_seeds(seed, runs)
    return [case("baseline", 0, seeds[0])] + [case(f"run {k + 1}", walkers, s) for k, s in enumerate(seeds)]


def _pct(values: np.ndarray, q: float) -> float | None:
    return float(np.percentile(values, q)) if values.size else None


def walker_figures(rows: Sequence[Mapping[str, Any]], baseline: Mapping[str, Any]) -> dict[str, Any]:
    """The figures of a Monte Carlo with walkers (see the module docstring) from its
    runs' ``rows`` and the ``baseline`` row (the same task without walkers)."""
    ran, counts = _ran(rows)
    online = [r["online"] or {} for r in ran]
    gaps = np.array([o["min_mover_gap"] for o in online if o.get("min_mover_gap") is not None], dtype=float)
    ms = np.array([m for o in online for m in o.get("replan_ms") or ()], dtype=float)
    t0 = baseline.get("sim_time") if baseline.get("status") == "ok" and baseline.get("reached_goal") else None
    lost = np.array(
        [r["sim_time"] - t0 for r in ran if t0 is not None and r["reached_goal"] and r["sim_time"] is not None],
        dtype=float,
    )
    return {
        **counts,
        "mover_contacts": sum(int(o.get("mover_contacts") or 0) for o in online),
        "runs_with_mover_contacts": sum(1 for o in online if o.get("mover_contacts")),
        "contacts_at_rest": sum(int(o.get("contacts_at_rest") or 0) for o in online),
        "min_mover_gap": {"worst": float(gaps.min()) if gaps.size else None},
        "replans": sum(int(o.get("replans") or 0) for o in online),
        "replan_attempts": int(ms.size),
        "replan_ms": {"p50": _pct(ms, 50.0), "p99": _pct(ms, 99.0), "max": float(ms.max()) if ms.size else None},
        "stops": sum(int(o.get("stops") or 0) for o in online),
        "blocked": sum(1 for o in online if o.get("blocked")),
        "collisions": sum(1 for r in ran if r["collisions"]),
        "time_lost": {
            "median": _pct(lost, 50.0),
            "p95": _pct(lost, 95.0),
            "max": float(lost.max()) if lost.size else None,
            "baseline": t0,
        },
    }


def _s(value: float | None, unit: str = "s", digits: int = 2) -> str:
    return "n/a" if value is None else f"{value:.{digits}f} {unit}"


def walker_lines(figures: Mapping[str, Any]) -> list[str]:
    """The figures as the few lines ``arcpath simulate --walkers N --runs K`` prints."""
    n = figures["runs"]
    clean = figures["clean"]
    ms, lost = figures["replan_ms"], figures["time_lost"]
    lines = [
        f"  runs: {n}, clean: {round(clean * n)} ({100.0 * clean:.1f} %)",
        f"  contacts with a walker while moving: {figures['mover_contacts']} "
        f"(in {figures['runs_with_mover_contacts']} runs), at rest: {figures['contacts_at_rest']}",
        f"  closest approach to a walker: {_u(figures['min_mover_gap']['worst'])} (surface to surface)",
        f"  protective stops: {figures['stops']}, runs blocked: {figures['blocked']}, "
        f"runs with a collision: {figures['collisions']}",
        f"  replans: {figures['replans']} new paths of {figures['replan_attempts']} plannings, latency "
        f"p50 {_s(ms['p50'], 'ms', 1)}, p99 {_s(ms['p99'], 'ms', 1)}, max {_s(ms['max'], 'ms', 1)}",
        f"  time lost vs the run without walkers ({_s(lost['baseline'])}): median {_s(lost['median'])}, "
        f"95th percentile {_s(lost['p95'])}, max {_s(lost['max'])}",
    ]
    return lines + _not_run_lines(figures)
