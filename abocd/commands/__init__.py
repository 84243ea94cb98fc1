"""One module per ``abocd`` subcommand; each defines ``register(subparsers)``."""
