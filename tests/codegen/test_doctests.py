"""The doctests of ``symdesign.codegen``.

The folder ``codegen/`` is installed as ``symdesign.codegen``; pytest's
``--doctest-modules`` would import it from its folder as a package of its own, plain
``codegen``.  Its modules are imported here by their installed names instead, and
every docstring example they hold is run.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest
import symdesign.codegen

MODULES = sorted(m.name for m in pkgutil.walk_packages(symdesign.codegen.__path__, "symdesign.codegen."))


def test_every_codegen_module_is_found():
    assert {"symdesign.codegen.generate", "symdesign.codegen.render", "symdesign.codegen.spec"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} doctest examples of {name} failed"
