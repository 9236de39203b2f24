"""One module per ``semipark`` subcommand, each with ``add_arguments(parser)`` and ``run(args)``."""
