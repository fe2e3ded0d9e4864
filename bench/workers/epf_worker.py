"""Shortest point-robot paths with extremitypathfinder (runs inside ``bench/.venv-epf``).

Reads the same job as ``visgraph_worker.py``. The floor is the boundary
polygon (counter-clockwise) and each obstacle a hole (clockwise, as the
library requires; the job's polygons are counter-clockwise).

Each repeat stores (and so prepares) the environment from scratch and
answers the first query, timed together; the other queries then run on the
last environment. Prints one JSON object like ``visgraph_worker.py``.
"""

import json
import sys
import time

from extremitypathfinder import PolygonEnvironment

__all__ = ["main"]


def main() -> None:
    job = json.load(sys.stdin)
    x0, y0, x1, y1 = job["bounds"]
    boundary = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    holes = [[tuple(p) for p in poly[::-1]] for poly in job["polygons"]]
    queries = [(tuple(a), tuple(b)) for a, b in job["queries"]]
    times, builds = [], []
    for _ in range(int(job["repeats"])):
        t0 = time.perf_counter()
        env = PolygonEnvironment()
        env.store(boundary, holes, validate=False)
        t1 = time.perf_counter()
        _, first = env.find_shortest_path(*queries[0])
        times.append(time.perf_counter() - t0)
        builds.append(t1 - t0)
    lengths = [first] + [env.find_shortest_path(a, b)[1] for a, b in queries[1:]]
    lengths = [None if L is None else float(L) for L in lengths]
    print(json.dumps({"times_s": times, "build_s": builds, "lengths": lengths, "versions": _versions()}))


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in ("extremitypathfinder", "numpy", "numba", "networkx"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


if __name__ == "__main__":
    main()
