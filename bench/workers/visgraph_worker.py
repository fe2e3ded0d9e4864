"""Shortest point-robot paths with pyvisgraph (runs inside ``bench/.venv-visgraph``).

Reads one JSON object on stdin::

    {"bounds": [xmin, ymin, xmax, ymax], "polygons": [[[x, y], ...], ...],
     "queries": [[[x0, y0], [x1, y1]], ...], "repeats": 3}

Each repeat builds the visibility graph from scratch and answers the first
query (timed together); the other queries then run on the last graph.
Prints one JSON object: times_s and build_s per repeat, one length (u) per
query, and the versions used.
"""

import itertools
import json
import math
import sys
import time

import pyvisgraph as vg

__all__ = ["main"]


def _length(path) -> float:
    return sum(math.hypot(q.x - p.x, q.y - p.y) for p, q in itertools.pairwise(path))


def main() -> None:
    job = json.load(sys.stdin)
    polygons = [[vg.Point(x, y) for x, y in poly] for poly in job["polygons"]]
    queries = [(vg.Point(*a), vg.Point(*b)) for a, b in job["queries"]]
    times, builds = [], []
    for _ in range(int(job["repeats"])):
        t0 = time.perf_counter()
        graph = vg.VisGraph()
        graph.build(polygons, workers=1, status=False)
        t1 = time.perf_counter()
        first = graph.shortest_path(*queries[0])
        times.append(time.perf_counter() - t0)
        builds.append(t1 - t0)
    lengths = [_length(first)] + [_length(graph.shortest_path(a, b)) for a, b in queries[1:]]
    print(json.dumps({"times_s": times, "build_s": builds, "lengths": lengths, "versions": _versions()}))


def _versions() -> dict:
    from importlib.metadata import version

    return {"pyvisgraph": version("pyvisgraph")}


if __name__ == "__main__":
    main()
