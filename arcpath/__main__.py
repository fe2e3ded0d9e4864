"""``python -m arcpath``: runs :func:`arcpath.cli.main` and exits with its code."""

import sys

from arcpath.cli import main

__all__: list[str] = []

sys.exit(main())
