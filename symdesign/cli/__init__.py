"""The ``symdesign`` command line (entry point :func:`main`).

One module per command family: :mod:`~symdesign.cli.design` (design, derive, check),
:mod:`~symdesign.cli.generate` (generate, regenerate), :mod:`~symdesign.cli.simulate`
(simulate, compare, validate), :mod:`~symdesign.cli.report`, :mod:`~symdesign.cli.effort`,
:mod:`~symdesign.cli.sweep`; :mod:`~symdesign.cli.common` holds what they share and
:mod:`~symdesign.cli.format` the text formatting; :mod:`~symdesign.cli.app` assembles them.
"""

from symdesign.cli.app import build_parser, main

__all__ = ["main", "build_parser"]
