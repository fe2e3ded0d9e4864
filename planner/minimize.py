"""Bound-constrained quasi-Newton minimisation (projected L-BFGS).

The refiner (:mod:`planner.refine`) minimises a smooth closed-form cost of a
few dozen placements, some of them boxed (a radius between its floor and a
largest gain). :func:`minimize_bounded` does that with the method of
L-BFGS-B's family that fits such small problems: the limited-memory BFGS
direction (two-loop recursion) on the variables that are free, the variables
held at a bound by a gradient pointing out of the box left where they are,
and a projected backtracking (Armijo) line search, so that every iterate is
inside the box and several variables can reach their bounds in one step.

It stops as L-BFGS-B does: when the projected gradient's largest component is
at most ``gtol``, when one iteration lowers the cost by at most ``ftol``
relative to the cost, or after ``max_iter`` iterations. It exists so that the
planner does not import ``scipy.optimize`` (about 0.3 s of a 1 s whole-process
plan) for a problem this size; ``tests/test_minimize.py`` checks it against
closed-form box-constrained optima and against SciPy's L-BFGS-B.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .params import check_range

__all__ = ["Minimum", "QuasiNewtonParams", "curvature_diagonal", "minimize_bounded"]

#: ``fun_and_grad(x) -> (value, gradient)``: the cost and its gradient at ``x``.
FunAndGrad = Callable[[np.ndarray], tuple[float, np.ndarray]]


@dataclass(frozen=True, slots=True)
class QuasiNewtonParams:
    """Stopping rules and line-search constants of :func:`minimize_bounded`.

    Attributes
    ----------
    max_iter : int
        Largest number of iterations (line searches).
    ftol : float
        Stop when an iteration lowers the cost by at most ``ftol * max(|f|, |f_new|, 1)``
        (L-BFGS-B's ``ftol``).
    gtol : float
        Stop when the projected gradient's largest component is at most this
        (L-BFGS-B's ``gtol``), in the cost's units per unit of the variable.
    memory : int
        Number of curvature pairs the inverse-Hessian model keeps.
    refresh : int
        0: the model starts from the identity scaled by the newest pair, as
        L-BFGS does. Otherwise every ``refresh`` iterations, starting with
        the first, the Hessian's diagonal is estimated again
        (:func:`curvature_diagonal`) and the model starts from its inverse
        (and forgets its pairs): the preconditioner for costs whose
        variables differ in curvature by orders of magnitude, as a turn's
        radius and its set-back angle do. It only changes the path to the
        optimum, not what counts as one.
    floor : float
        Diagonal entries below ``floor`` times the largest are raised to it,
        so a flat variable does not take an unbounded step.
    fd_step : float
        Relative step of :func:`curvature_diagonal`'s forward differences.
    armijo : float
        Sufficient-decrease constant of the line search (in (0, 1)).
    max_backtracks : int
        Halvings of the step before the line search gives up.
    """

    max_iter: int = 300
    ftol: float = 1e-12
    gtol: float = 1e-8
    memory: int = 10
    refresh: int = 0
    floor: float = 1e-3
    fd_step: float = 1e-6
    armijo: float = 1e-4
    max_backtracks: int = 40

    def __post_init__(self) -> None:
        owner = "QuasiNewtonParams"
        check_range(owner, "max_iter", self.max_iter, 0, lo_open=False)
        check_range(owner, "memory", self.memory, 1, lo_open=False)
        check_range(owner, "refresh", self.refresh, 0, lo_open=False)
        check_range(owner, "max_backtracks", self.max_backtracks, 1, lo_open=False)
        check_range(owner, "ftol", self.ftol, 0.0, lo_open=False)
        check_range(owner, "gtol", self.gtol, 0.0, lo_open=False)
        check_range(owner, "floor", self.floor, 0.0, 1.0, lo_open=True)
        check_range(owner, "fd_step", self.fd_step, 0.0, 1.0, lo_open=True)
        check_range(owner, "armijo", self.armijo, 0.0, 1.0, lo_open=True)
        if self.armijo >= 1:
            raise ValueError(f"{owner}.armijo must be < 1, got {self.armijo!r}")


@dataclass(frozen=True, slots=True)
class Minimum:
    """What :func:`minimize_bounded` found.

    Attributes
    ----------
    x : numpy.ndarray
        The best point, inside the bounds.
    fun : float
        The cost there.
    iterations : int
        Iterations run.
    evaluations : int
        Calls of the cost function.
    reason : str
        Why it stopped: ``"gtol"``, ``"ftol"``, ``"max_iter"`` or
        ``"line search"`` (no step along the search direction lowered the cost).
    """

    x: np.ndarray
    fun: float
    iterations: int
    evaluations: int
    reason: str

    @property
    def converged(self) -> bool:
        """True when it stopped on ``gtol`` or ``ftol``, not on a limit."""
        return self.reason in ("gtol", "ftol")


def _direction(
    g: np.ndarray, free: np.ndarray, pairs: list[tuple[np.ndarray, np.ndarray, float]], inv_diag: np.ndarray
) -> np.ndarray:
    """``-H g`` on the free variables (0 on the others), ``H`` the L-BFGS
    inverse-Hessian model of ``pairs`` (s, y, 1 / (y . s)), newest last."""
    q = np.where(free, g, 0.0)
    alphas = []
    for s, y, rho in reversed(pairs):
        a = rho * float(s @ q)
        q -= a * np.where(free, y, 0.0)
        alphas.append(a)
    if pairs:
        s, y, _ = pairs[-1]
        q *= inv_diag * (float(s @ y) / float(y @ (inv_diag * y)))
    else:
        q *= inv_diag
    for (s, y, rho), a in zip(pairs, reversed(alphas)):
        b = rho * float(y @ q)
        q += (a - b) * np.where(free, s, 0.0)
    return -np.where(free, q, 0.0)


def curvature_diagonal(
    fun_and_grad: FunAndGrad, x: np.ndarray, g: np.ndarray, lo: np.ndarray, hi: np.ndarray, rel_step: float
) -> np.ndarray:
    """The Hessian's diagonal at ``x`` (gradient ``g``) by forward differences
    of the gradient, each variable stepped by ``rel_step * max(1, |x_i|)``
    inwards from its bounds; ``n`` evaluations."""
    diag = np.empty(len(x))
    for i in range(len(x)):
        h = rel_step * max(1.0, abs(float(x[i])))
        if x[i] + h > hi[i]:
            h = -h
        moved = x.copy()
        moved[i] += h
        diag[i] = (float(np.asarray(fun_and_grad(moved)[1])[i]) - float(g[i])) / h
    return diag


def _preconditioner(diag: np.ndarray, floor: float) -> np.ndarray:
    """Inverse of a positive diagonal scaling: ``|diag|``, held at least
    ``floor`` times its largest entry (all ones where the diagonal is 0)."""
    mag = np.abs(diag)
    top = float(np.max(mag, initial=0.0))
    if not (top > 0 and math.isfinite(top)):
        return np.ones(len(diag))
    return 1.0 / np.maximum(mag, floor * top)


def minimize_bounded(
    fun_and_grad: FunAndGrad,
    x0: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    params: QuasiNewtonParams = QuasiNewtonParams(),
) -> Minimum:
    """Minimise ``fun_and_grad`` over the box ``lower <= x <= upper`` from ``x0``.

    Parameters
    ----------
    fun_and_grad : callable
        ``x -> (f, g)``: the cost and its gradient (a 1-D array like ``x``).
        A very large cost with any gradient marks points the line search
        steps back from.
    x0 : numpy.ndarray
        Start (1-D); it is clipped into the box.
    lower, upper : numpy.ndarray
        Bounds per variable, ``-inf`` / ``inf`` where there is none;
        ``lower <= upper``.
    params : QuasiNewtonParams
        Stopping rules, preconditioning and line-search constants.

    Returns
    -------
    Minimum
        The best point found, never worse than the (clipped) start.
    """
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.shape != np.shape(x0) or hi.shape != np.shape(x0) or np.any(lo > hi):
        raise ValueError("minimize_bounded: bounds must match x0 and lower <= upper")
    x = np.clip(np.asarray(x0, dtype=float), lo, hi)
    f, g = fun_and_grad(x)
    g = np.asarray(g, dtype=float)
    evaluations = 1
    pairs: list[tuple[np.ndarray, np.ndarray, float]] = []
    inv_diag = np.ones(len(x))
    reason = "max_iter"
    iterations = 0
    while iterations < params.max_iter:
        if float(np.max(np.abs(x - np.clip(x - g, lo, hi)), initial=0.0)) <= params.gtol:
            reason = "gtol"
            break
        if params.refresh and iterations % params.refresh == 0:
            inv_diag = _preconditioner(curvature_diagonal(fun_and_grad, x, g, lo, hi, params.fd_step), params.floor)
            evaluations += len(x)
            pairs.clear()
        iterations += 1
        free = ~(((x <= lo) & (g > 0)) | ((x >= hi) & (g < 0)))
        d = _direction(g, free, pairs, inv_diag)
        if not float(g @ d) < 0:  # the model is not positive definite on the free set
            pairs.clear()
            d = _direction(g, free, pairs, inv_diag)
        # With neither curvature pairs nor a scaling, a first step of unit
        # length, as L-BFGS-B takes.
        step = 1.0 if pairs or params.refresh else min(1.0, 1.0 / max(float(np.linalg.norm(d)), 1e-300))
        for _ in range(params.max_backtracks):
            trial = np.clip(x + step * d, lo, hi)
            f_new, g_new = fun_and_grad(trial)
            evaluations += 1
            if math.isfinite(f_new) and f_new <= f + params.armijo * float(g @ (trial - x)):
                break
            step *= 0.5
        else:
            reason = "line search"
            break
        g_new = np.asarray(g_new, dtype=float)
        s, y = trial - x, g_new - g
        sy = float(s @ y)
        if sy > np.finfo(float).eps * float(y @ y):
            pairs.append((s, y, 1.0 / sy))
            if len(pairs) > params.memory:
                pairs.pop(0)
        drop = f - f_new
        x, f, g = trial, float(f_new), g_new
        if drop <= params.ftol * max(abs(f), abs(f + drop), 1.0):
            reason = "ftol"
            break
    return Minimum(x=x, fun=float(f), iterations=iterations, evaluations=evaluations, reason=reason)
