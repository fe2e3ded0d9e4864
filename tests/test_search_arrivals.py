"""The search's dominance test, all earlier arrivals at once, against the
arrival-by-arrival formulation it replaced (:func:`arc_ok` and
:meth:`CostModel.arc_scalar` per earlier arrival)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.graph import FreeArcs
from arcpath.planner.search import Arrivals, CostModel, arc_ok
from arcpath.planner.tangents import TWO_PI


def _one_by_one(radius, free, cost, orient, angle, cost_in, earlier) -> bool:
    """An arrival is dominated when some earlier, no dearer arrival driven on along the circle costs no more."""
    for a, c in earlier:
        if c > cost_in:
            continue
        if radius == 0:
            return True
        ok, sweep = arc_ok(free, np.array([a]), np.array([angle]), orient)
        if ok[0] and c + cost.arc_scalar(radius, float(sweep[0])) <= cost_in:
            return True
    return False


def _random_free(rng: np.random.Generator) -> FreeArcs:
    m = int(rng.integers(0, 4))
    if m == 0:
        return FreeArcs(True, np.empty(0), np.empty(0))
    cuts = np.sort(rng.uniform(0.0, TWO_PI, 2 * m)) + rng.uniform(0.0, TWO_PI)
    return FreeArcs(False, np.mod(cuts[0::2], TWO_PI), np.mod(cuts[1::2], TWO_PI))


@pytest.mark.parametrize("objective", ["length", "time"])
def test_dominance_for_all_arrivals_at_once_is_the_one_by_one_test(objective):
    rng = np.random.default_rng(14)
    outcomes = []
    for _ in range(400):
        free = _random_free(rng)
        radius = 0.0 if rng.random() < 0.1 else float(rng.uniform(5.0, 40.0))
        cost = CostModel(objective)
        orient = float(rng.choice([-1.0, 1.0]))
        earlier = [(float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(0.0, 100.0))) for _ in range(5)]
        arrivals = Arrivals()
        for a, c in earlier:
            arrivals.add(free, a, c)
        for _ in range(10):
            angle = float(rng.uniform(-math.pi, math.pi))
            # Near the cost of driving on from a random earlier arrival, where the answer turns.
            a, c = earlier[int(rng.integers(len(earlier)))]
            if rng.random() < 0.1:  # a hair behind an earlier arrival: a full loop, taken as none
                angle = a - orient * 0.5e-8
            _, sweep = arc_ok(free, np.array([a]), np.array([angle]), orient)
            cost_in = c + cost.arc_scalar(radius, float(sweep[0])) + float(rng.uniform(-2.0, 2.0))
            if rng.random() < 0.05:  # exactly at it: ties count as dominated
                cost_in = c + cost.arc_scalar(radius, float(sweep[0]))
            want = _one_by_one(radius, free, cost, orient, angle, cost_in, earlier)
            got = arrivals.dominates(radius, free, cost, orient, angle, cost_in)
            assert got == want, (free, radius, orient, earlier, angle, cost_in)
            outcomes.append(want)
    # Both answers are exercised, often.
    assert 0.2 < np.mean(outcomes) < 0.8
