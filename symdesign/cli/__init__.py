"""The ``symdesign`` command line (entry point :func:`main`)."""

from symdesign.cli.commands import build_parser, main

__all__ = ["main", "build_parser"]
