"""The printed terms of the control law, cached on disk so that a regeneration needs no SymPy.

:mod:`~symdesign.codegen.printing` prints the law's arithmetic with SymPy's printers,
whose canonical term order decides the generated text.  The printed terms depend on
the spec's shape only — names, lengths of ``N1``/``N2``/``Dc``, loop, compensation
options, language — while the numbers are emitted separately (``constants()``).
:func:`printed_terms` therefore keys them by the spec's :func:`skeleton` (the spec
with every number replaced by its type: more than the shape, never less), the
language, and :func:`terms_source` (SymPy's version and the source of ``printing.py``
and of this module), and stores them in the derivation cache's folder as
``terms-LANG-HASH.json``, with the same envelope and checks as the derivation cache
(:func:`symdesign.symbolic.cache.read_entry`).  On a miss SymPy prints them and the
entry is written; an invalid entry is discarded with a one-line warning and reprinted.

Examples
--------
>>> spec = {"name": "v", "N1": [2.0], "N2": [1.0, 0.5], "Dc": [1.0, 0.25], "loop": "velocity",
...         "K": [0.3], "Pv": 50.0, "Pp": None, "Ti": 0.0005}
>>> printed_terms(spec, "python")["outer"]
'r*self.N1_0 - self.Dc_1*self._c1 - self.N2_0*y - self.N2_1*self._y1'
>>> skeleton(spec)["N2"], skeleton(spec)["Pp"]
(['<float>', '<float>'], None)
"""

from __future__ import annotations

import copy
import functools
import hashlib
import importlib
import json
from pathlib import Path
from typing import Any

from symdesign.codegen import printing
from symdesign.symbolic.cache import cache_dir, read_entry, sympy_version, write_entry

__all__ = ["printed_terms", "skeleton", "terms_source", "clear_memory_cache"]

_MEMORY: dict[str, dict[str, Any]] = {}


@functools.lru_cache(maxsize=1)
def terms_source() -> str:
    """Hash of SymPy's version and of the source of ``printing.py``, each backend's
    ``printer.py``, ``designs/inner_loop.py`` (the law it prints) and this module.

    Examples
    --------
    >>> len(terms_source())
    16
    """
    from symdesign.designs import inner_loop
    h = hashlib.sha256(sympy_version().encode())
    # printing.py prints the inner law as designs/inner_loop.py describes it.
    backends = [Path(importlib.import_module(cls.__module__).__file__) for cls in printing.PRINTERS.values()]
    for path in (Path(printing.__file__), *backends, Path(inner_loop.__file__), Path(__file__)):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def skeleton(obj: Any) -> Any:
    """``obj`` with every number replaced by ``"<int>"`` or ``"<float>"`` (lists keep their length).

    Strings, booleans and ``None`` stay, so names, kinds, options and lengths — all the
    printed terms can depend on — are kept.

    Examples
    --------
    >>> skeleton({"N1": [1.5, 2], "loop": "position", "on": True, "Pp": None})
    {'N1': ['<float>', '<int>'], 'loop': 'position', 'on': True, 'Pp': None}
    """
    if isinstance(obj, dict):
        return {k: skeleton(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [skeleton(v) for v in obj]
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, int):
        return "<int>"
    if isinstance(obj, float):
        return "<float>"
    raise TypeError(f"a controller spec holds plain data only, not {type(obj).__name__}")


def _print(spec: dict[str, Any], lang: str) -> dict[str, Any]:
    """What :func:`printed_terms` caches, printed with SymPy."""
    comp = None
    if spec.get("compensation") is not None:
        comp = printing.compensation_terms(spec, lang)
    return {"outer": printing.outer_terms(spec, lang), "inner": printing.inner_terms(spec, lang),
            "comp": comp}


def _check(payload: dict[str, Any]) -> str | None:
    """What is wrong with a printed-terms payload, or ``None``."""
    if set(payload) != {"outer", "inner", "comp"}:
        return "has a payload that is not the printed outer, inner and comp terms"
    inner, comp = payload["inner"], payload["comp"]
    if not (isinstance(payload["outer"], str) and isinstance(inner, dict) and inner
            and all(isinstance(v, str) for v in inner.values())):
        return "has outer or inner terms that are not text"
    if comp is not None and not (isinstance(comp, dict)
                                 and all(v is None or isinstance(v, str) for v in comp.values())):
        return "has compensation terms that are not text"
    return None


def printed_terms(spec: dict[str, Any], lang: str, *, use_disk: bool = True) -> dict[str, Any]:
    """``{"outer": ..., "inner": {...}, "comp": {...} | None}`` of ``spec`` in ``lang``.

    Exactly :func:`~symdesign.codegen.printing.outer_terms`,
    :func:`~symdesign.codegen.printing.inner_terms` and (with compensation)
    :func:`~symdesign.codegen.printing.compensation_terms` — from memory, from the
    disk cache, or printed by SymPy and stored.

    Examples
    --------
    >>> spec = {"name": "p", "N1": [2.0], "N2": [1.0], "Dc": [1.0], "loop": "position",
    ...         "K": [0.3, 40.0], "Pv": 50.0, "Pp": 1500.0, "Ti": 0.0005}
    >>> printed_terms(spec, "c")["inner"]["rv"]
    'p_Pp*(c - q)'
    """
    if lang not in ("python", "c"):
        raise ValueError(f"language {lang!r} is not 'python' or 'c'")
    shape = json.dumps({"lang": lang, "spec": skeleton(spec)}, sort_keys=True)
    key = f"terms-{lang}-{hashlib.sha256((shape + terms_source()).encode()).hexdigest()[:24]}"
    if key not in _MEMORY:
        path = cache_dir() / f"{key}.json"
        terms = read_entry(path, key=key, source=terms_source(), check=_check) if use_disk else None
        if terms is None:
            terms = _print(spec, lang)
            if use_disk:
                write_entry(path, key=key, source=terms_source(), payload=terms,
                            sympy=sympy_version(), name=spec.get("name"))
        _MEMORY[key] = terms
    return copy.deepcopy(_MEMORY[key])


def clear_memory_cache() -> None:
    """Forget the printed terms held in memory (the disk cache stays).

    Examples
    --------
    >>> clear_memory_cache()
    """
    _MEMORY.clear()
