"""Exact shortest and fastest line–arc paths for a point robot among obstacles.

Scenes, geometry (lines and arcs; lengths in u, angles in rad), the tangent
graph, the route search and the independent checker. Import from the
submodules (e.g. :mod:`planner.plan`, :mod:`planner.scene_io`); this package
re-exports nothing.
"""

__all__: list[str] = []
