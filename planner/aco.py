"""The seed paper's ant colony planner, done properly: a MAX–MIN Ant System on the tangent graph.

The seed paper (section 5.2) picks the O→B route with an ant colony run on a
hand-made network of 15 corner nodes joined by straight-line distances, then
refines the arcs by hand; it gets 854.3759. Here the ants walk the planner's
own query graph (:class:`planner.search.QueryGraph`): an ant's state is a
directed tangent, i.e. a circle left and a circle joined, each with its
direction of travel. Moving on costs the arc on the circle joined plus the
next tangent, so every complete tour *is* a feasible line–arc path.

ACO only chooses the route. Its best tour becomes a topology (the circles
wrapped and their turn directions), and the geometry comes from the exact
planner's machinery (:mod:`planner.route`): the same placement refinement
and validation the exact planner applies to its own candidates. On a
two-point shortest-path query that refinement changes nothing, so the ACO
path is never shorter than the exact one, which is the point of comparing them.

A route through waypoints is walked leg by leg: each waypoint offers the
exact planner's ring of candidate turning circles, an ant's leg ends on one
of them (entered in either direction, driven round to the waypoint) and its
next leg leaves from there. Pheromone lives on each leg's tangents.

The algorithm is Stützle & Hoos's MAX–MIN Ant System (MMAS, 2000), a variant of
Dorigo's Ant System:

* An ant at tangent ``e`` moves to a feasible successor ``f`` with probability
  ``∝ tau[f]**alpha * eta[e, f]**beta``, ``eta = 1 / cost(e → f)``, where the
  cost is the arc plus the next tangent (plus the final arc into a waypoint
  circle). With ``heuristic="goal"`` the cost also counts a lower bound on
  the rest of the leg, the straight line from the end of ``f`` to its goal.
  An ant never joins a circle it has already visited in the leg (tabu list),
  nor a tangent from which the leg's goal cannot be reached at all. An ant
  left with no allowed move, or past the step cap, is a dead end: discarded
  and counted. (Letting stuck ants step back instead completes every ant but,
  measured, yields long wandering tours, five times the run time and no
  better results.)
* After each generation every pheromone value evaporates,
  ``tau <- (1 - rho) * tau``, with ``rho`` = :attr:`AcoParams.evaporation`,
  the *fraction that evaporates*: the paper's Matlab code uses
  ``P = 0.8`` exactly so (``T0 = (1-P)*T0 + ...``). Then one ant deposits
  ``1 / L`` on every tangent of its tour (``L`` its cost: length in u or
  time in s): the generation's best ant, and the best-so-far ant every
  :data:`_GLOBAL_BEST_EVERY` generations.
* Pheromone is kept in ``[tau_min, tau_max]`` with ``tau_max = 1 / (rho L*)``
  (``L*`` the best-so-far cost) and Stützle & Hoos's
  ``tau_min = tau_max (1 - p**(1/n)) / ((avg - 1) p**(1/n))``, ``p`` =
  :attr:`AcoParams.p_best`, ``n`` the steps of the best tour, ``avg`` the mean
  number of choices per step. Pheromone starts at ``tau_max`` (the first
  generation's best sets it).

All ants of a generation walk in lock-step, vectorised with NumPy; every random
draw comes from ``numpy.random.default_rng(seed)``, so a run is reproducible.
The move tables are built once per run by expanding the query graph from the
start, so on a lazy (large) graph the whole reachable graph is worked out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .errors import NoPathError
from .geometry import Line, Path, Point
from .graph import Circle, TangentGraph
from .refine import refine_stops
from .route import RouteParams, as_stops, chain_stops, circle_terminals, ring_layers
from .search import CostModel, QueryGraph, SearchResult, arc_ok
from .tangents import TWO_PI
from .tolerances import GEOMETRY_TOL

__all__ = ["HEURISTICS", "AcoParams", "AcoResult", "aco_path", "aco_route"]

#: The move heuristics ``eta`` an ant may use (see :class:`AcoParams`).
HEURISTICS = ("step", "goal")

#: Default ``beta`` per heuristic, measured on random 30-obstacle scenes (docs/aco_vs_exact.md).
_DEFAULT_BETA = {"step": 1.0, "goal": 5.0}

#: The best-so-far ant (instead of the generation's best) deposits every this
#: many generations (Stützle & Hoos's mixed schedule).
_GLOBAL_BEST_EVERY = 5

#: A waypoint's arc (in and out together) must stay this far (rad) below a full turn.
_LOOP_SLACK = 1e-6

#: A step costing less than this (u or s) counts as this much in ``eta = 1/cost``.
_MIN_STEP_COST = 1e-9


def _is_int(x) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool)


@dataclass(frozen=True, slots=True)
class AcoParams:
    """Parameters of the MAX–MIN Ant System.

    Attributes
    ----------
    ants : ants per generation (the paper: 50)
    generations : generations run (the paper: 100)
    evaporation : ``rho`` in ``(0, 1]``, the fraction of pheromone that
        evaporates each generation, ``tau <- (1 - rho) tau + deposit``
        (the paper's ``P = 0.8``)
    alpha : pheromone exponent (>= 0)
    beta : heuristic exponent (>= 0); None: 1 for ``heuristic="step"``, 5 for
        ``"goal"``. Dorigo's usual 2–5 suits the TSP, where every city is
        visited; on the tangent graph the cheapest move is mostly a short hop
        round the same obstacle, not progress, and a large ``beta`` with the
        step heuristic traps ants in detours (docs/aco_vs_exact.md).
    heuristic : ``"step"``: ``eta = 1 / (arc + tangent)``, the textbook choice;
        ``"goal"``: ``eta = 1 / (arc + tangent + straight line to the goal)``
    seed : seed (>= 0) of the run's random generator
    p_best : MMAS's probability that a converged colony rebuilds the best tour,
        which fixes ``tau_min``; in ``(0, 1)``
    max_steps : step cap per ant and leg; None: the number of circles of the
        leg's query graph (a leg joins each circle at most once, so it is never longer)
    """

    ants: int = 50
    generations: int = 100
    evaporation: float = 0.8
    alpha: float = 1.0
    beta: float | None = None
    heuristic: str = "step"
    seed: int = 1
    p_best: float = 0.05
    max_steps: int | None = None

    def __post_init__(self) -> None:
        if not _is_int(self.ants) or self.ants < 1:
            raise ValueError(f"ants must be an integer >= 1, got {self.ants!r}")
        if not _is_int(self.generations) or self.generations < 1:
            raise ValueError(f"generations must be an integer >= 1, got {self.generations!r}")
        if not _is_int(self.seed) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        if not (isinstance(self.evaporation, (int, float)) and 0.0 < self.evaporation <= 1.0):
            raise ValueError(f"evaporation must be in (0, 1], got {self.evaporation!r}")
        if self.heuristic not in HEURISTICS:
            raise ValueError(f"heuristic must be one of {', '.join(HEURISTICS)}, got {self.heuristic!r}")
        if self.beta is None:
            object.__setattr__(self, "beta", _DEFAULT_BETA[self.heuristic])
        for name in ("alpha", "beta"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
        if not (isinstance(self.p_best, (int, float)) and 0.0 < self.p_best < 1.0):
            raise ValueError(f"p_best must be in (0, 1), got {self.p_best!r}")
        if self.max_steps is not None and (not _is_int(self.max_steps) or self.max_steps < 1):
            raise ValueError(f"max_steps must be an integer >= 1 or None, got {self.max_steps!r}")


@dataclass(frozen=True)
class AcoResult:
    """The best route an ant colony found and how the colony converged.

    Attributes
    ----------
    path : the best tour as a line–arc path, placed by the exact planner's refinement
    cost : the path's cost (u for ``"length"``, s for ``"time"``)
    tour_cost : the tour's cost on the graph, before refinement (equal to
        ``cost`` for two-point shortest paths)
    chains : per leg, the tour's tangents (indices into that leg's query graph)
    best_per_generation : best-so-far tour cost after each generation (inf before the first tour)
    mean_per_generation : mean cost of the generation's complete tours (nan if none)
    completed_per_generation : complete tours per generation
    dead_ends : ants that got stuck or ran out of steps, over the run
    generation_of_best : generation (0-based) that first found the best tour
    params : the parameters used
    objective : ``"length"`` or ``"time"``
    """

    path: Path
    cost: float
    tour_cost: float
    chains: tuple[tuple[int, ...], ...]
    best_per_generation: tuple[float, ...]
    mean_per_generation: tuple[float, ...]
    completed_per_generation: tuple[int, ...]
    dead_ends: int
    generation_of_best: int
    params: AcoParams
    objective: str

    def to_json(self) -> dict:
        """The ``"aco"`` block of ``arcpath plan --json`` (non-finite values as null)."""

        def num(x: float):
            return float(x) if math.isfinite(x) else None

        p = self.params
        return {
            "best_per_generation": [num(x) for x in self.best_per_generation],
            "mean_per_generation": [num(x) for x in self.mean_per_generation],
            "completed_per_generation": list(self.completed_per_generation),
            "generations": p.generations,
            "ants": p.ants,
            "seed": p.seed,
            "evaporation": p.evaporation,
            "alpha": p.alpha,
            "beta": p.beta,
            "heuristic": p.heuristic,
            "p_best": p.p_best,
            "dead_ends": self.dead_ends,
            "generation_of_best": self.generation_of_best,
            "tour_cost": self.tour_cost,
            "cost": self.cost,
        }


@dataclass(frozen=True)
class _Leg:
    """One leg of a route as padded move tables.

    Rows ``0 .. n_t-1`` are the leg's tangents, row ``n_t + s`` its source
    terminal ``s``. ``nxt[r, k]`` is the k-th tangent that may follow row
    ``r`` (-1: none) and ``cost[r, k]`` what that move costs (arc plus tangent,
    plus the final arc when it ends the leg); ``rest[r, k]`` the goal
    heuristic's estimate of the remaining cost. ``joins[r]`` is the circle a
    tangent joins (a source row: its own circle), ``term[r]`` the target
    terminal a tangent ends the leg in (-1: none). ``viable[s]``: the leg's
    goal can be reached from source ``s``. ``sweep_in[r]`` is the angle (rad)
    a leg-ending tangent still drives round its waypoint circle to the
    waypoint, ``sweep_out[r, k]`` the angle a source row's move first drives
    from the waypoint (0 elsewhere): an ant may not loop a waypoint circle,
    so the two together stay below a full turn.
    """

    q: QueryGraph
    n_t: int
    nxt: np.ndarray
    cost: np.ndarray
    rest: np.ndarray
    joins: np.ndarray
    term: np.ndarray
    viable: np.ndarray
    sweep_in: np.ndarray
    sweep_out: np.ndarray
    sources: list
    targets: list


def _leg(
    graph: TangentGraph,
    here: list[Circle],
    there: list[Circle],
    cost: CostModel,
    goal: Point,
    onward: np.ndarray | None,
) -> _Leg:
    """The move tables of the leg from the circles ``here`` to the circles
    ``there`` (route terminals as the exact planner sets them up). ``onward``
    marks the terminals of ``there`` from which the rest of the route can go on."""
    srcs = circle_terminals(here)
    tgts = [replace(t, circle=t.circle + len(here)) for t in circle_terminals(there)]
    q = QueryGraph(graph, here + there, [s.circle for s in srcs], [t.circle for t in tgts], cost)
    ns = q.n_static
    term_at = {(ns + t.circle, q.orient_of(ns + t.circle, t.orient)): ti for ti, t in enumerate(tgts)}
    tgt_circles = {ns + t.circle for t in tgts}
    src_moves = [q.leaving(ns + s.circle, s.orient, s.angle) for s in srcs]
    t = q.tangents
    src_sweeps = [
        _sweeps(q, ns + s.circle, s.orient, np.full(len(d), s.angle), t.a1[d]) for s, (d, _) in zip(srcs, src_moves)
    ]
    moves: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    ends: dict[int, tuple[int, float, float]] = {}  # tangent -> (terminal, finish cost, sweep)
    todo = [int(e) for d, _ in src_moves for e in d]
    empty = (np.empty(0, dtype=int), np.empty(0))
    while todo:  # expand the graph from the sources (a lazy graph grows here)
        e = todo.pop()
        if e in moves:
            continue
        t = q.tangents
        j = int(t.to[e])
        if j in tgt_circles:
            moves[e] = empty
            ti = term_at.get((j, float(t.s_to[e])))
            if ti is not None and (onward is None or onward[ti]):
                fc = q.finish_cost(e, tgts[ti])
                if math.isfinite(fc):
                    sweep = _sweeps(q, j, float(t.s_to[e]), np.array([t.a2[e]]), np.array([tgts[ti].angle]))[0]
                    ends[e] = (ti, fc, float(sweep))
            continue
        moves[e] = q.successors(e)
        todo.extend(int(f) for f in moves[e][0] if int(f) not in moves)
    t = q.tangents
    n_t = len(t.length)
    rows = [moves.get(e, empty) for e in range(n_t)] + src_moves
    # Keep only moves into tangents the goal can be reached from.
    preds: list[list[int]] = [[] for _ in range(n_t)]
    for r, (d, _) in enumerate(rows[:n_t]):
        for f in d.tolist():
            preds[f].append(r)
    reach = np.zeros(n_t, dtype=bool)
    todo = list(ends)
    reach[todo] = True
    while todo:
        for r in preds[todo.pop()]:
            if not reach[r]:
                reach[r] = True
                todo.append(r)
    term = np.full(n_t + len(srcs), -1, dtype=int)
    finish = np.zeros(n_t)
    sweep_in = np.zeros(n_t + len(srcs))
    for e, (ti, fc, sw) in ends.items():
        term[e], finish[e], sweep_in[e] = ti, fc, sw
    out = [np.zeros(len(d)) for d, _ in rows[:n_t]] + src_sweeps
    rows = [(d[reach[d]], c[reach[d]] + finish[d[reach[d]]], o[reach[d]]) for (d, c), o in zip(rows, out)]
    width = max(1, max(len(d) for d, _, _ in rows))
    nxt = np.full((len(rows), width), -1, dtype=int)
    step = np.full((len(rows), width), np.inf)
    sweep_out = np.zeros((len(rows), width))
    for r, (d, c, o) in enumerate(rows):
        nxt[r, : len(d)] = d
        step[r, : len(d)] = c
        sweep_out[r, : len(d)] = o
    if n_t:
        left = np.where(term[:n_t] >= 0, 0.0, cost.lower_bound(np.hypot(t.p2[:, 0] - goal[0], t.p2[:, 1] - goal[1])))
        rest = np.where(nxt >= 0, np.append(left, 0.0)[nxt], 0.0)
    else:
        rest = np.zeros_like(step)
    joins = np.concatenate([t.to, [ns + s.circle for s in srcs]]).astype(int)
    viable = np.array([len(d) > 0 for d, _, _ in rows[n_t:]], dtype=bool)
    return _Leg(q, n_t, nxt, step, rest, joins, term, viable, sweep_in, sweep_out, srcs, tgts)


def _sweeps(q: QueryGraph, circle: int, orient: float, a_from: np.ndarray, a_to: np.ndarray) -> np.ndarray:
    """Angles (rad) driven round ``circle`` from ``a_from`` to ``a_to`` (0 on a point)."""
    if q.radii[circle] == 0 or len(a_to) == 0:
        return np.zeros(len(a_to))
    return np.asarray(arc_ok(q.free[circle], a_from, a_to, q.orient_of(circle, orient))[1], dtype=float)


@dataclass(frozen=True)
class _Walk:
    """One leg walked by a generation: per ant, whether it reached the leg's
    end, the cost, the tangents (-1 padded), the terminal it ended in."""

    complete: np.ndarray
    cost: np.ndarray
    chain: np.ndarray
    term: np.ndarray
    sweep: np.ndarray
    dead: int


def _walk(
    leg: _Leg,
    tau_a: np.ndarray,
    eta_b: np.ndarray,
    start: np.ndarray,
    active: np.ndarray,
    swept: np.ndarray,
    max_steps: int,
    rng: np.random.Generator,
) -> _Walk:
    """Let the ``active`` ants walk ``leg`` in lock-step from the rows ``start``,
    each step a roulette on ``tau_a[f] * eta_b[row, k]`` among the allowed
    moves; ``swept`` is what each ant already drove round its start circle
    (rad). An ant with no allowed move, or still walking after ``max_steps``,
    is a dead end."""
    n_ants = len(start)
    n_circles = len(leg.q.circles)
    ix = np.arange(n_ants)
    cur = start.copy()
    chain = np.full((n_ants, max_steps), -1, dtype=int)
    step_cost = np.zeros((n_ants, max_steps))
    visited = np.zeros((n_ants, n_circles), dtype=bool)
    visited[ix, leg.joins[start]] = True
    alive = active.copy()
    complete = np.zeros(n_ants, dtype=bool)
    dead = 0
    for step in range(max_steps):
        idx = ix[alive]
        if len(idx) == 0:
            break
        rows = cur[idx]
        cand = leg.nxt[rows]  # (m, K); -1 pads, masked (they index the last row)
        ok = (cand >= 0) & ~visited[idx[:, None], leg.joins[cand]]
        if step == 0:  # no loop round the waypoint circle the leg starts on
            ok &= swept[idx, None] + leg.sweep_out[rows] < TWO_PI - _LOOP_SLACK
        cum = np.cumsum(np.where(ok, tau_a[cand] * eta_b[rows], 0.0), axis=1)
        total = cum[:, -1]
        stuck = total <= 0.0
        if stuck.any():
            alive[idx[stuck]] = False
            dead += int(stuck.sum())
            go = ~stuck
            idx, rows, cand, cum, total = idx[go], rows[go], cand[go], cum[go], total[go]
        # Roulette: the first option whose cumulative weight exceeds the draw
        # (always one of positive weight, as the draw stays below the total).
        r = np.minimum(rng.random(len(idx)) * total, np.nextafter(total, 0.0))
        pick = np.argmax(cum > r[:, None], axis=1)
        f = cand[np.arange(len(idx)), pick]
        chain[idx, step] = f
        step_cost[idx, step] = leg.cost[rows, pick]
        visited[idx, leg.joins[f]] = True
        cur[idx] = f
        fin = leg.term[f] >= 0
        complete[idx[fin]] = True
        alive[idx[fin]] = False
    dead += int(alive.sum())  # out of steps
    cost = np.zeros(n_ants)
    for a in ix[complete]:  # left to right, as the exact search adds them
        cost[a] = math.fsum(step_cost[a][chain[a] >= 0])
    return _Walk(complete, cost, chain, np.where(complete, leg.term[cur], -1), leg.sweep_in[cur], dead)


def _tau_min(tau_max: float, n: int, avg: float, p_best: float) -> float:
    """Stützle & Hoos's lower pheromone bound for ``n`` decisions among ``avg`` options."""
    root = p_best ** (1.0 / max(n, 1))
    if avg <= 1.0:
        return tau_max / (2.0 * max(n, 1))
    return min(tau_max, tau_max * (1.0 - root) / ((avg - 1.0) * root))


def _leg_error(graph: TangentGraph, points: list[Point], i: int) -> NoPathError:
    """The error for leg ``i`` (points i to i + 1), which has no route in the graph."""
    from .diagnose import separation

    names = [f"{p[0]:g},{p[1]:g}" for p in points]
    n = len(points) - 1
    leg = f" (leg {i + 1} of {n})" if n > 1 else ""
    why = separation(graph.scene, points[i], points[i + 1], names[i], names[i + 1])
    if why is not None:
        return NoPathError(f"no collision-free path from {names[i]} to {names[i + 1]}{leg}: {why}")
    return NoPathError(
        f"no path found from {names[i]} to {names[i + 1]}{leg}: the tangent graph's "
        f"{len(graph.circles)} turning circles hold no route for it; one may still exist"
    )


def aco_route(
    graph: TangentGraph,
    points: list[Point],
    objective: str = "length",
    params: AcoParams = AcoParams(),
    route_params: RouteParams | None = None,
) -> AcoResult:
    """Best line–arc path through ``points`` in order that an ant colony finds.

    Parameters
    ----------
    graph : the scene's tangent graph for ``objective``
        (:meth:`planner.plan.Planner.graph_for`)
    points : route points (u), start first; headings free
    objective : ``"length"`` (u) or ``"time"`` (s at the scene's speed law)
    params : the colony's parameters
    route_params : the exact planner's waypoint circles and refinement settings

    Returns
    -------
    AcoResult

    Raises
    ------
    NoPathError : some leg has no route in the graph (the message names it,
        and says "no collision-free path" and why only where the grown
        obstacles prove it), or no ant of the whole run completed a tour
    """
    route_params = route_params if route_params is not None else RouteParams()
    cost_model = CostModel.for_scene(graph.scene, objective)
    g_count, n_ants = params.generations, params.ants
    points = [(float(p[0]), float(p[1])) for p in points]
    # A point repeated back to back is visited once, as in the exact planner.
    points = [p for k, p in enumerate(points) if k == 0 or math.dist(p, points[k - 1]) > GEOMETRY_TOL]
    if len(points) == 1:
        zeros = (0.0,) * g_count
        path = Path((Line(points[0], points[0]),))
        return AcoResult(path, 0.0, 0.0, (), zeros, zeros, (n_ants,) * g_count, 0, 0, params, objective)
    layers = ring_layers(graph.scene, points, objective, route_params)
    legs: list[_Leg] = []
    onward = None
    for i in reversed(range(len(layers) - 1)):
        leg = _leg(graph, layers[i], layers[i + 1], cost_model, points[i + 1], onward)
        if not leg.viable.any():
            raise _leg_error(graph, points, i)
        legs.insert(0, leg)
        onward = leg.viable
    assert params.beta is not None, "AcoParams.__post_init__ replaces a None beta with the default"
    beta = float(params.beta)
    with np.errstate(divide="ignore"):
        etas = [
            np.where(
                leg.nxt >= 0,
                np.maximum(leg.cost + (leg.rest if params.heuristic == "goal" else 0.0), _MIN_STEP_COST) ** -beta,
                0.0,
            )
            for leg in legs
        ]
    caps = [params.max_steps or len(leg.q.circles) for leg in legs]
    opts = np.concatenate([(leg.nxt >= 0).sum(axis=1) for leg in legs])
    avg_opts = float(opts[opts > 0].mean())

    rng = np.random.default_rng(params.seed)
    rho = float(params.evaporation)
    taus = [np.ones(len(leg.nxt)) for leg in legs]  # uniform until the first tour sets tau_max
    tau_max = tau_min = math.nan
    best_cost, best_chains, best_gen = math.inf, None, -1
    best_hist, mean_hist, done_hist = [], [], []
    dead = 0
    for gen in range(g_count):
        alive = np.ones(n_ants, dtype=bool)
        total = np.zeros(n_ants)
        start = np.full(n_ants, legs[0].n_t)  # leg 0 has one source: the start point
        swept = np.zeros(n_ants)
        walks = []
        for i, leg in enumerate(legs):
            w = _walk(leg, taus[i] ** float(params.alpha), etas[i], start, alive, swept, caps[i], rng)
            swept = w.sweep
            dead += w.dead
            walks.append(w)
            alive = w.complete
            total += w.cost
            if i + 1 < len(legs):
                start = legs[i + 1].n_t + np.maximum(w.term, 0)
        done = np.flatnonzero(alive)
        done_hist.append(len(done))
        deposit = None
        if len(done):
            a = int(done[np.argmin(total[done])])
            it_cost = float(total[a])
            it_chains = [w.chain[a][w.chain[a] >= 0] for w in walks]
            mean_hist.append(float(np.mean(total[done])))
            if it_cost < best_cost:
                if best_chains is None:  # MMAS starts every trail at tau_max
                    for tau in taus:
                        tau[:] = 1.0 / (rho * it_cost)
                best_cost, best_chains, best_gen = it_cost, it_chains, gen
                tau_max = 1.0 / (rho * best_cost)
                tau_min = _tau_min(tau_max, sum(len(c) for c in best_chains), avg_opts, params.p_best)
            use_best = (gen + 1) % _GLOBAL_BEST_EVERY == 0
            deposit = (best_chains, best_cost) if use_best else (it_chains, it_cost)
        else:
            mean_hist.append(math.nan)
        if best_chains is not None:
            for i, tau in enumerate(taus):
                tau *= 1.0 - rho
                if deposit is not None:
                    chains, cost = deposit
                    assert chains is not None, "deposit holds it_chains, or best_chains which is set in this branch"
                    tau[chains[i]] += 1.0 / max(cost, _MIN_STEP_COST)
                np.clip(tau, tau_min, tau_max, out=tau)
        best_hist.append(best_cost)
    if best_chains is None:
        raise NoPathError(
            f"the ant colony completed no tour in {g_count} generations of {n_ants} ants "
            f"({dead} dead ends): use more ants, generations or max_steps"
        )
    pairs: list = []
    src = 0
    for leg, ch in zip(legs, best_chains):
        ti = int(leg.term[ch[-1]])
        res = SearchResult(
            np.array([0.0]),
            np.array([0]),
            [ch.tolist()],
            leg.q.tangents,
            leg.q.circles,
            [leg.sources[src]],
            [leg.targets[ti]],
        )
        stops = chain_stops(res, 0, leg.q.n_static)
        pairs = pairs[:-1] + stops if pairs else stops
        src = ti
    cost, path = refine_stops(graph, as_stops(pairs), cost_model, route_params.max_radius_gain)
    return AcoResult(
        path,
        float(cost),
        best_cost,
        tuple(tuple(int(e) for e in ch) for ch in best_chains),
        tuple(best_hist),
        tuple(mean_hist),
        tuple(done_hist),
        dead,
        best_gen,
        params,
        objective,
    )


def aco_path(
    graph: TangentGraph, start: Point, goal: Point, params: AcoParams = AcoParams(), objective: str = "length"
) -> AcoResult:
    """:func:`aco_route` from ``start`` to ``goal`` (u)."""
    return aco_route(graph, [start, goal], objective, params)
