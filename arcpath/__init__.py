"""The ``arcpath`` command line: argument parsing on top of :mod:`planner` and :mod:`sim`.

The entry point is :func:`arcpath.cli.main`; this package re-exports nothing.
"""

__all__: list[str] = []
