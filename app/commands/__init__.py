"""CLI sub-commands, one module per topic; each defines ``register(subparsers)``."""
