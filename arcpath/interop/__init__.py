"""Real-world formats in and out: floor maps become scenes, plans become orders.

One module per format. Each imports the planner only (never the controllers,
the simulation, rerun or the CLI), so a format can be read or written from the
library API alone; ``tests/test_architecture.py`` enforces it.
"""
