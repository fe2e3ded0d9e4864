"""One module per ``arcpath`` subcommand, each with ``add_parser(sub)`` and ``run(args)``."""

__all__: list[str] = []
