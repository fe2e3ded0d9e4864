"""The refiner's analytic gradient (issue 14) against a finite-difference witness.

:meth:`Refiner.value_and_grad` differentiates the closed-form cost (tangent
lengths, arc sweeps, the v(rho) time law) by the chain rule. The witness here
shares none of that: Richardson-extrapolated central differences of
:meth:`Refiner.total` in each placement (one-sided where a corner's radius sits
on a kink at its lower bound), on random topologies of waypoint, corner and
offset circles and on hand-made hard ones: tiny arcs, near-zero sweeps, radii at
their lower bound, near-tangent circles. A gradient with a term dropped fails.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner import refine
from arcpath.planner.graph import Circle
from arcpath.planner.refine import Refiner, Stop
from arcpath.planner.route import best_route, graph_for
from arcpath.planner.scene import PolygonObstacle, Scene
from arcpath.planner.search import CostModel
from arcpath.planner.speed import turn_pace, turn_pace_slope
from arcpath.planner.tangents import TWO_PI

from .common import seed_scene

#: Clearance (u) and smallest turning radius (u) of the synthetic scenes.
CLEARANCE, MIN_RADIUS = 2.0, 1.0

#: The witness and the analytic gradient agree within RTOL * max(1, |witness|).
RTOL = 1e-5


def _scene() -> Scene:
    return Scene("gradient", (-500.0, -500.0, 2000.0, 2000.0), CLEARANCE, MIN_RADIUS)


def _point(p) -> Stop:
    return Stop(Circle(p, 0.0, "point", -1, p), 1.0, None, point=True)


def _waypoint(w, phi: float, rho: float, orient: float) -> Stop:
    c = (w[0] + rho * math.cos(phi), w[1] + rho * math.sin(phi))
    return Stop(Circle(c, rho, "waypoint", -1, w), orient, w)


def _corner(anchor, core: float, rho: float, back: float, psi: float, orient: float) -> Stop:
    c = (anchor[0] + back * math.cos(psi), anchor[1] + back * math.sin(psi))
    return Stop(Circle(c, rho, "disc" if core else "corner", 0, anchor, core), orient)


def _kinked(ref: Refiner, j: int, x: np.ndarray) -> bool:
    """Whether placement ``j`` is a corner's radius at the kink where its
    set-back reaches 0 (the cost is differentiable only from above there)."""
    i = ref.owner[j]
    c = ref.stops[i].circle
    return ref.kinds[i] == "corner" and j == ref.offsets[i] and x[j] - c.core - ref.scene.clearance <= 1e-12


def _witness(ref: Refiner, x: np.ndarray, h: float) -> np.ndarray:
    """Richardson-extrapolated finite differences of :meth:`Refiner.total`."""
    out = np.zeros(len(x))
    for j in range(len(x)):

        def f(step: float, j: int = j) -> float:
            xp = np.array(x, dtype=float)
            xp[j] += step
            return ref.total(xp)

        if _kinked(ref, j, x):  # forward: (2 D+(h/2) - D+(h)), error O(h^2)
            f0 = f(0.0)
            out[j] = 2 * (f(h / 2) - f0) / (h / 2) - (f(h) - f0) / h
        else:  # central: (4 D(h/2) - D(h)) / 3, error O(h^4)
            out[j] = (4 * (f(h / 2) - f(-h / 2)) / h - (f(h) - f(-h)) / (2 * h)) / 3
    return out


def _mismatch(ref: Refiner, x: np.ndarray, h: float) -> float:
    """Largest gap between the analytic gradient and the witness, relative to max(1, |witness|)."""
    value, grad = ref.value_and_grad(x)
    assert value == ref.total(x)
    w = _witness(ref, x, h)
    return float(np.max(np.abs(grad - w) / np.maximum(1.0, np.abs(w)), initial=0.0))


def _smooth_at(ref: Refiner, x: np.ndarray, margin: float) -> bool:
    """Whether ``x`` is at least ``margin`` (rad, u) from the cost's jumps:
    every sweep (and a waypoint arc's parts) away from 0 and a full turn, and
    every tangent longer than ``margin``."""
    geo = ref.geometry(x, 0, len(ref.stops) - 1)
    if geo is None or min((L for _, _, L in geo["lines"].values()), default=1.0) < margin:
        return False
    sweeps = [s for _, s in geo["arcs"].values()] + [p for parts in geo["parts"].values() for p in parts]
    return all(margin < s % TWO_PI < TWO_PI - margin for s in sweeps)


def _random_stops(rng: np.random.Generator, objective: str) -> list[Stop]:
    """A start, 2-6 circles of every kind the objective moves, an end, spaced so every tangent exists."""
    stops = [_point((0.0, 0.0))]
    n = int(rng.integers(2, 7))
    for m in range(1, n + 1):
        p = (70.0 * m, float(rng.uniform(-30, 30)))
        orient = float(rng.choice([-1.0, 1.0]))
        kind = rng.choice(["waypoint", "corner", "disc"])
        if kind == "waypoint":
            rho = float(rng.choice([MIN_RADIUS, rng.uniform(MIN_RADIUS, 15.0)]))
            stops.append(_waypoint(p, float(rng.uniform(0, TWO_PI)), rho, orient))
            continue
        core = 0.0 if kind == "corner" else float(rng.uniform(1.0, 8.0))
        if objective == "time":  # radius from the bound up; the set-back follows
            rho = float(rng.choice([core + CLEARANCE, rng.uniform(core + CLEARANCE, core + 15.0)]))
            back = rho - core - CLEARANCE
        else:  # wider than core plus clearance: an offset circle
            rho = float(rng.uniform(core + CLEARANCE + 0.5, core + 15.0))
            back = float(rng.uniform(0.0, rho - core - CLEARANCE))
        stops.append(_corner(p, core, rho, back, float(rng.uniform(0, TWO_PI)), orient))
    stops.append(_point((70.0 * (n + 1), float(rng.uniform(-30, 30)))))
    return stops


@pytest.mark.parametrize("objective", ["time", "length"])
def test_gradient_matches_witness_on_random_topologies(objective: str) -> None:
    rng = np.random.default_rng(14)
    cost = CostModel(objective)
    checked = 0
    for _ in range(150):
        ref = Refiner(_random_stops(rng, objective), _scene(), cost, 40.0)
        x0, bounds = ref.x0()
        kinds = {k for k in ref.kinds if k is not None}
        assert kinds <= ({"waypoint", "corner"} if objective == "time" else {"waypoint", "offset"})
        for trial in range(3):
            x = x0.copy()
            if trial:  # somewhere else inside the bounds
                x += rng.normal(size=len(x)) * rng.choice([0.05, 1.0])
                lo = [-np.inf if b[0] is None else b[0] for b in bounds]
                hi = [np.inf if b[1] is None else b[1] for b in bounds]
                x = np.clip(x, lo, hi)
            if not _smooth_at(ref, x, 1e-3):
                continue
            checked += 1
            assert _mismatch(ref, x, 1e-4) < RTOL
    assert checked > 300  # the jumps skipped are few


def _hard_cases():
    """(name, stops, objective, x or None for the unrefined placement, step u)."""
    d = CLEARANCE
    out = []
    for objective in ("time", "length"):
        for core, delta in ((0.0, 1e-2), (8.0, 1e-2), (8.0, 1e-4), (8.0, 1e-6)):
            # A corner (core 0) or disc (core 8 u) poking delta above the
            # straight line from start to end: a tiny arc with a near-zero
            # sweep (about delta / 25 rad), its radius at its lower bound (time:
            # set-back 0, the kink) or an offset circle (length).
            rho = core + d if objective == "time" else core + d + 1.0
            back = 0.0 if objective == "time" else 0.5
            anchor = (50.0, -rho + delta + back)
            stops = [_point((0.0, 0.0)), _corner(anchor, core, rho, back, -math.pi / 2, -1.0), _point((100.0, 0.0))]
            name = f"{objective} near-zero sweep {delta:g} core {core:g}"
            out.append((name, stops, objective, None, min(1e-2 * delta, 1e-5)))
        for eps in (1e-2, 1e-4):
            # Two circles turning opposite ways, eps apart: their inner tangent
            # is near zero length (near-tangent circles).
            r1, r2 = 3.0, 4.0
            c2 = (50.0 + r1 + r2 + eps, 20.0)
            stops = [
                _point((0.0, -30.0)),
                _waypoint((50.0 + r1, 20.0), math.pi, r1, 1.0),
                _waypoint((c2[0] - r2, 20.0), 0.0, r2, -1.0),
                _point((150.0, 60.0)),
            ]
            out.append((f"{objective} near-tangent {eps:g}", stops, objective, None, 1e-3 * eps))
        # Waypoint circles at the smallest radius, one tiny arc through its waypoint.
        stops = [
            _point((0.0, 0.0)),
            _waypoint((60.0, 0.5), -math.pi / 2, MIN_RADIUS, -1.0),
            _waypoint((140.0, 30.0), 1.0, MIN_RADIUS, 1.0),
            _point((220.0, 0.0)),
        ]
        out.append((f"{objective} waypoint radius at its bound", stops, objective, None, 1e-6))
    # The time law where it bends most (v(rho) halves at rho = 10 u).
    stops = [_point((0.0, 0.0)), _corner((80.0, 30.0), 0.0, 10.0, 8.0, 1.0, 1.0), _point((160.0, -20.0))]
    out.append(("time law at its knee", stops, "time", None, 1e-6))
    return out


@pytest.mark.parametrize("case", _hard_cases(), ids=lambda c: c[0])
def test_gradient_matches_witness_on_hard_cases(case) -> None:
    _, stops, objective, x, h = case
    ref = Refiner(stops, _scene(), CostModel(objective), 40.0)
    x = ref.x0()[0] if x is None else x
    assert _smooth_at(ref, x, 2 * h)
    assert _mismatch(ref, x, h) < RTOL


def test_hard_cases_are_hard() -> None:
    """The hard cases are what they claim: sweeps and tangents that small, radii at their bound."""
    cases = {name: (Refiner(stops, _scene(), CostModel(obj), 40.0), obj) for name, stops, obj, _, _ in _hard_cases()}
    ref, _ = cases["time near-zero sweep 1e-06 core 8"]
    x = ref.x0()[0]
    geo = ref.geometry(x, 0, 2)
    assert 0 < geo["arcs"][1][1] < 1e-7 and _kinked(ref, 0, x)
    ref, _ = cases["length near-tangent 0.0001"]
    geo = ref.geometry(ref.x0()[0], 0, 3)
    assert 0 < geo["lines"][1][2] < 0.05


def test_gradient_on_the_seed_routes() -> None:
    """On the seed tour's own topologies, unrefined and perturbed."""
    scene = seed_scene()
    pts = dict(scene.points)
    route = [pts[k] for k in "OABCO"]
    rng = np.random.default_rng(3)
    for objective in ("time", "length"):
        plan = best_route(graph_for(scene, objective), route, objective)
        ref = Refiner(list(plan.stops), scene, CostModel.for_scene(scene, objective), 40.0)
        x0, _ = ref.x0()
        for x in (x0, x0 + rng.normal(size=len(x0)) * 1e-2):
            assert _smooth_at(ref, x, 1e-3)
            assert _mismatch(ref, x, 1e-5) < RTOL


def test_witness_catches_a_dropped_term(monkeypatch: pytest.MonkeyPatch) -> None:
    """The comparison can fail: with the time law's slope dropped from the
    gradient (the pace taken as constant in the radius) it does."""
    rng = np.random.default_rng(14)
    ref = Refiner(_random_stops(rng, "time"), _scene(), CostModel("time"), 40.0)
    x = ref.x0()[0] + 0.5
    assert _smooth_at(ref, x, 1e-3) and _mismatch(ref, x, 1e-5) < RTOL
    monkeypatch.setattr(refine, "turn_pace_slope", lambda *a: 0.0)
    assert _mismatch(ref, x, 1e-5) > 100 * RTOL


def test_turn_pace_slope_is_the_derivative() -> None:
    for rho in (0.5, 5.0, 9.0, 10.0, 12.0, 30.0):
        h = 1e-6
        fd = (turn_pace(rho + h) - turn_pace(rho - h)) / (2 * h)
        assert turn_pace_slope(rho) == pytest.approx(fd, rel=1e-7, abs=1e-12)
    # where the pace is capped (exp overflow) it is flat
    assert turn_pace_slope(1.0, turn_a=800.0) == 0.0


# --- the constraint Jacobian of the constrained (SLSQP) refinement ----------------


def _constrained_cases():
    """(scene, points, objective): turns squeezed between corners, where the
    constrained refinement's margins matter (walls with a 12 u gap; the seed
    floor at clearance 5, turning radius 30)."""
    gap = 12.0
    left = PolygonObstacle("wall left", ((0, 100), (100 - gap / 2, 100), (100 - gap / 2, 104), (0, 104)))
    right = PolygonObstacle("wall right", ((100 + gap / 2, 100), (200, 100), (200, 104), (100 + gap / 2, 104)))
    walls = Scene("walls", (0, 0, 200, 200), 5.0, 30.0, obstacles=(left, right))
    seed = seed_scene().with_changes(clearance=5.0, min_turn_radius=30.0)
    out = [(walls, [(100.0, 20.0), (160.0, 180.0)], obj) for obj in ("length", "time")]
    out += [(seed, [seed.point(k) for k in route], obj) for route in ("CO", "OABCO") for obj in ("length", "time")]
    return out


def _jacobian_mismatch(ref: Refiner, x: np.ndarray, h: float = 1e-6) -> tuple[float, float]:
    """(largest gap between :meth:`Refiner.margins_jacobian` and central
    differences of :meth:`Refiner.margins`, relative to max(1, |witness|),
    over the entries where the margin is smooth; the share of entries that
    are not). An entry is not smooth where the forward and backward
    differences disagree (a margin switching branch within the step)."""
    jac = ref.margins_jacobian(x)
    base = ref.margins(x)
    fwd, bwd = np.zeros_like(jac), np.zeros_like(jac)
    for j in range(len(x)):
        e = np.zeros(len(x))
        e[j] = h
        fwd[:, j] = (ref.margins(x + e) - base) / h
        bwd[:, j] = (base - ref.margins(x - e)) / h
    witness = (fwd + bwd) / 2
    scale = np.maximum(1.0, np.abs(witness))
    smooth = np.abs(fwd - bwd) < 1e-3 * scale
    gap = np.abs(jac - witness) / scale
    return float(np.max(gap[smooth], initial=0.0)), float(1 - smooth.mean())


@pytest.mark.parametrize("case", range(6))
def test_margins_jacobian_matches_witness(case: int) -> None:
    scene, points, objective = _constrained_cases()[case]
    graph = graph_for(scene, objective, points=tuple(points))
    plan = best_route(graph, points, objective)
    ref = Refiner(list(plan.stops), scene, CostModel.for_scene(scene, objective), 40.0)
    x0, bounds = ref.x0()
    rng = np.random.default_rng(case)
    lo = [-np.inf if b[0] is None else b[0] for b in bounds]
    hi = [np.inf if b[1] is None else b[1] for b in bounds]
    for scale in (0.05, 0.5, 2.0):
        x = np.clip(x0 + rng.normal(size=len(x0)) * scale, lo, hi)
        gap, kinked = _jacobian_mismatch(ref, x)
        assert gap < 1e-5 and kinked < 0.02


def test_margins_jacobian_witness_catches_a_dropped_term(monkeypatch: pytest.MonkeyPatch) -> None:
    """The comparison can fail: with the ends of a segment not moving the
    distances to polygon edges (that gradient dropped) it does."""
    scene, points, objective = _constrained_cases()[0]
    graph = graph_for(scene, objective, points=tuple(points))
    plan = best_route(graph, points, objective)
    ref = Refiner(list(plan.stops), scene, CostModel.for_scene(scene, objective), 40.0)
    x = ref.x0()[0] + 0.3
    assert _jacobian_mismatch(ref, x)[0] < 1e-5
    monkeypatch.setattr(refine, "_point_to_segments_gradient", lambda p, a, b: np.zeros((len(a), 2)))
    assert _jacobian_mismatch(ref, x)[0] > 1e-2


@pytest.mark.parametrize("objective", ["time", "length"])
def test_value_is_total_bit_for_bit(objective: str) -> None:
    """value_and_grad works on Python floats (the optimiser's inner loop),
    :meth:`Refiner.total` on the array's NumPy scalars: the same operations,
    so the same cost to the last bit, on random topologies and the seed tour's."""
    rng = np.random.default_rng(41)
    cost = CostModel(objective)
    refs = [Refiner(_random_stops(rng, objective), _scene(), cost, 40.0) for _ in range(60)]
    scene = seed_scene()
    pts = dict(scene.points)
    plan = best_route(graph_for(scene, objective), [pts[k] for k in "OABCO"], objective)
    refs.append(Refiner(list(plan.stops), scene, CostModel.for_scene(scene, objective), 40.0))
    checked = 0
    for ref in refs:
        x0, _ = ref.x0()
        for scale in (0.0, 1e-3, 0.3):
            x = x0 + rng.normal(size=len(x0)) * scale
            value, _ = ref.value_and_grad(x)
            if value < 1e12:
                assert value == ref.total(x), (value, ref.total(x))
                checked += 1
    assert checked > 150
