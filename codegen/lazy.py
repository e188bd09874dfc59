"""Modules imported on first use: ``from symdesign.codegen.lazy import sympy as sp``.

:mod:`~symdesign.codegen.printing` prints the control law with SymPy, but a
regeneration whose printed terms are cached (:mod:`~symdesign.codegen.terms_cache`)
needs none of it; importing SymPy through this stand-in defers its cost (most of a
second) to the first attribute actually used.  Nothing is put into ``sys.modules``
until then.

Examples
--------
>>> math = LazyModule("math")
>>> math.sqrt(4.0), "sqrt" in vars(math)      # loaded on first use, then kept
(2.0, True)
"""

from __future__ import annotations

import importlib
import types
from typing import Any

__all__ = ["LazyModule", "sympy"]


class LazyModule(types.ModuleType):
    """A stand-in for the module ``name`` that imports it when an attribute is first read.

    Dunder names are not forwarded, so introspection (``hasattr(m, "__wrapped__")``, as
    doctest's finder does) does not import the module.
    """

    def __getattr__(self, attr: str) -> Any:
        if attr.startswith("__") and attr.endswith("__"):
            raise AttributeError(f"{self.__name__!r} (not imported yet) has no attribute {attr!r} here")
        value = getattr(importlib.import_module(self.__name__), attr)
        setattr(self, attr, value)
        return value


#: SymPy, imported on first use.
sympy = LazyModule("sympy")
