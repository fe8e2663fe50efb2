"""The ``wmr-mj`` command line (entry point :func:`main`); one module a subcommand."""

from .main import main

__all__ = ["main"]
