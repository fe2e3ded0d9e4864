"""planner.minimize: the refiner's bound-constrained quasi-Newton minimiser.

Witnesses: box-constrained quadratics built around a known optimum (its
Karush-Kuhn-Tucker conditions fix it in closed form), SciPy's L-BFGS-B on a
bounded Rosenbrock valley, and the seed tour's own time refinements, whose
curvatures differ by 1e7 and on which plain L-BFGS stops at its cap.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import minimize

from arcpath.planner import refine
from arcpath.planner.minimize import QuasiNewtonParams, curvature_diagonal, minimize_bounded
from arcpath.planner.plan import Planner

from .common import seed_scene

PRECONDITIONED = QuasiNewtonParams(max_iter=2000, refresh=50, ftol=0.0, gtol=1e-10)
PLAIN = QuasiNewtonParams(max_iter=2000, ftol=0.0, gtol=1e-10)


def _boxed_quadratic(seed: int, n: int, condition: float):
    """A convex quadratic on a box with its optimum x* known: written as
    f(x) = d'Ad/2 + g*'d in d = x - x* (so that f* = 0 and the line search is
    not starved by round-off of a large f*), with the gradient g* at x* 0 on
    the free variables and pointing out of the box on the ones held at a
    bound."""
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    scales = np.logspace(0, np.log10(condition), n)
    rng.shuffle(scales)
    a = (q * np.geomspace(1.0, 10.0, n)) @ q.T  # mildly coupled ...
    a = a * np.sqrt(np.outer(scales, scales))  # ... with curvatures over `condition`
    lo, hi = -rng.uniform(1, 3, n), rng.uniform(1, 3, n)
    x_star = rng.uniform(lo, hi)
    g_star = np.zeros(n)
    at_lo = rng.random(n) < 0.25
    at_hi = ~at_lo & (rng.random(n) < 0.25)
    x_star[at_lo], x_star[at_hi] = lo[at_lo], hi[at_hi]
    g_star[at_lo] = rng.uniform(0.1, 1.0, at_lo.sum())
    g_star[at_hi] = -rng.uniform(0.1, 1.0, at_hi.sum())

    def fg(x):
        d = x - x_star
        ad = a @ d
        return float(d @ ad / 2 + g_star @ d), ad + g_star

    return fg, lo, hi, x_star


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("params", [PLAIN, PRECONDITIONED], ids=["plain", "preconditioned"])
def test_a_boxed_quadratic_reaches_its_known_optimum(seed, params):
    fg, lo, hi, x_star = _boxed_quadratic(seed, 12, 1e4)
    x0 = np.random.default_rng(100 + seed).uniform(lo, hi)
    res = minimize_bounded(fg, x0, lo, hi, params)
    assert res.converged
    assert np.all((res.x >= lo) & (res.x <= hi))
    assert np.max(np.abs(res.x - x_star)) < 1e-6
    assert res.fun < 1e-9


@pytest.mark.parametrize("seed", [0, 1])
def test_preconditioning_pays_where_curvatures_differ_by_orders_of_magnitude(seed):
    """Curvatures over 1e5, 200 iterations: the preconditioned run converges,
    plain L-BFGS is still far off."""
    fg, lo, hi, x_star = _boxed_quadratic(seed, 24, 1e5)
    x0 = (lo + hi) / 2
    plain = minimize_bounded(fg, x0, lo, hi, replace(PLAIN, max_iter=200))
    scaled = minimize_bounded(fg, x0, lo, hi, replace(PRECONDITIONED, max_iter=200))
    assert scaled.reason == "gtol" and np.max(np.abs(scaled.x - x_star)) < 1e-9
    assert plain.reason == "max_iter" and np.max(np.abs(plain.x - x_star)) > 1e-2


@pytest.mark.parametrize("upper", [0.5, 2.0])
def test_a_bounded_rosenbrock_valley_agrees_with_scipy(upper):
    def fg(x):
        f = float(np.sum(100 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))
        g = np.zeros_like(x)
        g[:-1] = -400 * x[:-1] * (x[1:] - x[:-1] ** 2) - 2 * (1 - x[:-1])
        g[1:] += 200 * (x[1:] - x[:-1] ** 2)
        return f, g

    n = 6
    lo, hi = np.full(n, -2.0), np.full(n, upper)
    x0 = np.full(n, -1.2)
    ref = minimize(fg, x0, jac=True, method="L-BFGS-B", bounds=list(zip(lo, hi)), options={"ftol": 0, "gtol": 1e-10})
    for params in (PLAIN, PRECONDITIONED):
        res = minimize_bounded(fg, x0, lo, hi, params)
        assert res.fun <= ref.fun + 1e-10
        assert np.max(np.abs(res.x - ref.x)) < 1e-5


def test_the_seed_time_refinements_beat_scipy_at_the_same_cap(monkeypatch):
    """The refinements of the seed tour O A B C O under the time objective,
    with the refiner's own settings, against SciPy's L-BFGS-B with the same
    stopping rules and iteration cap, and against the optimum both reach when
    run to 5000 iterations. Where SciPy stops (its cap, or its own ftol rule
    some iterations before it) depends on the machine's floating point and
    BLAS, so only the outcome is asserted: ours converges, to within 1e-9 of
    the long run's optimum, and ends at or below SciPy's value (to 1e-12 of
    the optimum, a round-off's worth)."""
    problems = []
    real = refine.minimize_bounded

    def spy(fg, x0, lo, hi, params):
        problems.append((fg, x0.copy(), lo, hi))
        return real(fg, x0, lo, hi, params)

    scene = seed_scene()
    monkeypatch.setattr(refine, "minimize_bounded", spy)
    Planner(scene).plan([scene.point(n) for n in "OABCO"], objective="time")
    hard = [p for p in problems if len(p[1]) >= 30]
    assert len(hard) >= 2
    for fg, x0, lo, hi in hard:
        ours = minimize_bounded(fg, x0, lo, hi, refine.FREE_SEARCH)
        bounds = [(a if np.isfinite(a) else None, b if np.isfinite(b) else None) for a, b in zip(lo, hi)]
        opts = {
            "maxiter": refine.FREE_SEARCH.max_iter,
            "ftol": refine.FREE_SEARCH.ftol,
            "gtol": refine.FREE_SEARCH.gtol,
        }
        scipy_capped = minimize(fg, x0, jac=True, method="L-BFGS-B", bounds=bounds, options=opts)
        best = minimize_bounded(fg, x0, lo, hi, QuasiNewtonParams(max_iter=5000, ftol=0.0, gtol=1e-10, refresh=50))
        assert ours.converged
        assert scipy_capped.nit <= opts["maxiter"]
        assert ours.fun <= scipy_capped.fun + 1e-12 * abs(best.fun)
        assert ours.fun - best.fun < 1e-9 * best.fun


def test_it_never_ends_worse_than_its_start_and_backs_off_walls():
    """A wall (cost 1e12, the refiner's "no tangent") just past the optimum's
    side: the line search steps back from it, and the result is inside."""

    def fg(x):
        if x[0] > 1.5:
            return 1e12, np.zeros(2)
        return float((x[0] - 2) ** 2 + 10 * x[1] ** 2), np.array([2 * (x[0] - 2), 20 * x[1]])

    lo, hi = np.full(2, -np.inf), np.full(2, np.inf)
    res = minimize_bounded(fg, np.array([0.0, 1.0]), lo, hi, QuasiNewtonParams())
    assert res.fun <= fg(np.array([0.0, 1.0]))[0]
    assert res.x[0] <= 1.5
    assert res.fun < 0.3


def test_a_start_outside_the_box_is_clipped_and_bounds_are_checked():
    def fg(x):
        return float(np.sum((x - 5) ** 2)), 2 * (x - 5)

    res = minimize_bounded(fg, np.array([9.0, -9.0]), np.zeros(2), np.ones(2))
    assert np.allclose(res.x, [1.0, 1.0]) and res.reason == "gtol"
    with pytest.raises(ValueError, match="lower <= upper"):
        minimize_bounded(fg, np.zeros(2), np.ones(2), np.zeros(2))
    with pytest.raises(ValueError, match="match x0"):
        minimize_bounded(fg, np.zeros(2), np.zeros(3), np.ones(3))


def test_curvature_diagonal_matches_the_closed_form_and_steps_inwards():
    hi = np.array([np.inf, np.inf, 2.0])  # the last variable sits at its upper bound

    def fg(x):
        if np.any(x > hi):
            raise AssertionError(f"evaluated outside the box at {x}")
        return float(np.sum(np.exp(x) + x**4)), np.exp(x) + 4 * x**3

    x = np.array([0.5, -1.0, 2.0])
    diag = curvature_diagonal(fg, x, fg(x)[1], np.full(3, -np.inf), hi, 1e-6)
    assert np.allclose(diag, np.exp(x) + 12 * x**2, rtol=1e-5)


@pytest.mark.parametrize(
    ("field", "value"),
    [("max_iter", -1), ("memory", 0), ("refresh", -1), ("ftol", -1e-3), ("floor", 0.0), ("armijo", 1.0)],
)
def test_params_are_range_checked(field, value):
    with pytest.raises(ValueError, match=f"QuasiNewtonParams.{field}"):
        QuasiNewtonParams(**{field: value})


def test_planning_the_seed_tour_for_time_does_not_import_scipy_optimize():
    """The reason the minimiser exists: ``scipy.optimize`` costs a planning
    process about 0.3 s to import, and only the constrained refinement needs it."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from arcpath.planner.plan import Planner\n"
        "from arcpath.planner.scene_io import load_scene\n"
        "from arcpath.scenes import bundled_scene_path\n"
        "scene = load_scene(bundled_scene_path('cumcm2012'))\n"
        "r = Planner(scene).plan([scene.point(n) for n in 'OABCO'], objective='time')\n"
        "print(round(r.time, 4), 'scipy.optimize' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["546.4343", "False"]
