"""The derivation cache: where entries live, how they are keyed and checked, and the
:class:`Derivation` they hold.

:func:`derive` returns the :class:`Derivation` of a :class:`~symdesign.config.Structure`
from memory, from disk, or — on a miss only — by running the SymPy pipeline of
:mod:`symdesign.symbolic.derivation` and storing the result.  This module imports no
SymPy: a derivation read from disk evaluates its printed closed forms with numpy, and
parses the closed forms into SymPy expressions only when they are asked for.

Entries are JSON files in :func:`cache_dir` (``$SYMDESIGN_CACHE_DIR``, else
``$XDG_CACHE_HOME/symdesign``, else ``~/.cache/symdesign``), keyed by the structure and
by :func:`source_hash`.  An entry holds its format version, its key, a ``payload`` and
the payload's ``digest``: the SHA-256 of the payload's canonical JSON followed by the
source hash.  :func:`read_entry` checks all of it, and the payload's schema, before a
payload is used (the evaluator text is executed), so a truncated, hand-edited or
foreign file is never run: it is discarded with a one-line warning (logger
``symdesign.symbolic.cache``) and rebuilt.  The digest detects corruption and stale or
edited entries; it is not a signature (whoever can write the cache folder can compute
it), so the cache folder must be as trusted as the code.  :func:`read_entry` and
:func:`write_entry` also serve the code generator's printed-terms cache.

Examples
--------
>>> from symdesign.config import Structure
>>> d = derive(Structure("velocity", "tanh", "settling", "deadbeat", "design", "step"))
>>> out = d.evaluate({"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "lam": 2.0, "T": 0.01,
...                   "Ts": 0.01, "PO": 0.05, "Pv": 50.975})
>>> [round(float(x), 5) for x in out["Dp"]]
[1.0, -0.55015, 0.01832]
>>> payload = {"x": [1, 2]}
>>> entry_digest(payload, "abc") == entry_digest({"x": [1, 2]}, "abc") != entry_digest(payload, "abd")
True
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from symdesign.config import Structure
from symdesign.errors import ParameterError, UnknownQuantityError
from symdesign.symbolic.expressions import ARGUMENTS, QUANTITIES, map_expressions, map_text

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["Derivation", "derive", "cache_dir", "source_hash", "sympy_version", "clear_memory_cache",
           "entry_digest", "read_entry", "write_entry", "QUANTITIES", "ARGUMENTS", "DERIVATIONS_RUN",
           "check_wn_spec",
           "FORMAT"]

#: Format version of a cache entry (the envelope ``format, key, digest, payload``).
FORMAT = 2

def check_wn_spec(structure: Structure, numbers: dict[str, Any]) -> None:
    """Refuse to evaluate an ``exact``-rule structure without its ``wn_spec`` (else NaN).

    Examples
    --------
    >>> st = Structure("velocity", "omit", "settling", "deadbeat", "design", "step",
    ...                settling_rule="exact")
    >>> check_wn_spec(st, {"wn_spec": 391.2})
    >>> check_wn_spec(st, {"Ts": 0.01})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.errors.ParameterError: the settling rule 'exact' takes wn from the number wn_spec, ...
    """
    if structure.settling_rule == "exact" and "wn_spec" not in numbers:
        raise ParameterError("the settling rule 'exact' takes wn from the number wn_spec, which is "
                             "missing: evaluate at symdesign.designs.settling.design_numbers(cfg), "
                             "not at cfg.numbers()")


@functools.lru_cache(maxsize=1)
def sympy_version() -> str:
    """SymPy's version, from the installed distribution's metadata (SymPy is not imported).

    Examples
    --------
    >>> sympy_version().split(".")[0].isdigit()
    True
    """
    try:
        return metadata.version("sympy")
    except metadata.PackageNotFoundError:        # a SymPy not installed as a distribution
        import sympy
        return sympy.__version__


@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """Hash of the symbolic side's source files and SymPy's version (part of the cache key).

    Every ``.py`` file of :mod:`symdesign.symbolic` counts, in sorted order of its path,
    so a change anywhere in the derivation invalidates the cache.

    Examples
    --------
    >>> len(source_hash()), source_hash() == source_hash()
    (16, True)
    """
    h = hashlib.sha256(sympy_version().encode())
    here = Path(__file__).parent
    for path in sorted(here.rglob("*.py")):
        h.update(path.relative_to(here).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """The on-disk cache folder (see the module docstring).

    Examples
    --------
    >>> isinstance(cache_dir(), Path)
    True
    """
    if os.environ.get("SYMDESIGN_CACHE_DIR"):
        return Path(os.environ["SYMDESIGN_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "symdesign"


# ------------------------------------------------------------------------------ entries

def entry_digest(payload: Any, source: str) -> str:
    """SHA-256 (hex) of ``payload``'s canonical JSON followed by ``source`` (a source hash).

    Canonical: sorted keys, no whitespace, ASCII only.

    Examples
    --------
    >>> entry_digest({"b": 1, "a": [2]}, "s") == entry_digest({"a": [2], "b": 1}, "s")
    True
    """
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return hashlib.sha256((text + source).encode("utf-8")).hexdigest()


def _warn(path: Path, what: str) -> None:
    """One line on the ``symdesign.symbolic.cache`` logger (stderr when logging is not configured)."""
    import logging  # rarely needed: not at start-up
    logging.getLogger(__name__).warning("symdesign: warning: cache entry %s %s", path, " ".join(what.split()))


def read_entry(path: Path, *, key: str, source: str,
               check: Callable[[dict[str, Any]], str | None]) -> dict[str, Any] | None:
    """The payload of the cache entry at ``path``, or ``None`` when there is no valid one.

    Valid: a JSON object with ``format`` :data:`FORMAT`, this ``key``, a ``digest``
    equal to :func:`entry_digest` of its ``payload`` and ``source``, and a payload (an
    object) for which ``check`` returns ``None`` (else it returns what is wrong).  An
    invalid entry is reported in one warning line naming the file and is not used; no
    file is not an entry (no warning).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "k.json"
    ...     _ = write_entry(path, key="k", source="s", payload={"n": 1})
    ...     read_entry(path, key="k", source="s", check=lambda p: None)
    {'n': 1}
    """
    try:
        if not path.is_file():
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        _warn(path, f"cannot be read ({exc.strerror or exc}); ignoring it")
        return None
    except (ValueError, RecursionError):          # not UTF-8, not JSON, empty, absurdly nested
        _warn(path, "is not valid JSON; discarding it and rebuilding")
        return None
    try:
        problem = _check_envelope(data, key, source, check)
    except RecursionError:
        problem = "is nested too deeply"
    if problem is not None:
        _warn(path, f"{problem}; discarding it and rebuilding")
        return None
    return data["payload"]


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _check_envelope(data: Any, key: str, source: str,
                    check: Callable[[dict[str, Any]], str | None]) -> str | None:
    if not isinstance(data, dict):
        return f"is not a JSON object but {type(data).__name__}"
    fmt = data.get("format")
    if type(fmt) is not int or fmt != FORMAT:
        return f"has format {_short(fmt)}, not {FORMAT}"
    if data.get("key") != key:
        return f"has key {_short(data.get('key'))}, not {key!r}"
    payload, digest = data.get("payload"), data.get("digest")
    if not isinstance(payload, dict):
        return "has no payload object"
    if not isinstance(digest, str):
        return "has no digest"
    try:
        expected = entry_digest(payload, source)
    except ValueError:                            # NaN or infinity in the payload
        return "has a payload that is not plain JSON"
    if digest != expected:
        return "does not match its digest (edited, corrupted or written by other code)"
    return check(payload)


def write_entry(path: Path, *, key: str, source: str, payload: dict[str, Any], **meta: Any) -> bool:
    """Write a cache entry (``format``, ``key``, ``digest``, ``payload`` and ``meta``) atomically.

    Returns whether it was written.  The cache is an optimisation, never a requirement:
    a failure (a folder where the file should be, a read-only cache folder) is one
    warning line and the run continues without the disk cache; no temporary file is
    left behind.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_entry(Path(tmp) / "k.json", key="k", source="s", payload={})
    True
    """
    data = {**meta, "format": FORMAT, "key": key, "digest": entry_digest(payload, source),
            "payload": payload}
    text = json.dumps(data, sort_keys=True, indent=1)
    if path.exists() and not path.is_file():
        _warn(path, "is not a file (a folder?); continuing without the disk cache")
        return False
    import tempfile
    tmp: str | None = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        _warn(path, f"cannot be written ({exc.strerror or exc}); continuing without the disk cache")
        return False
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
    return True


# ---------------------------------------------------------------------- payload schema

_PAYLOAD_KEYS = ("definitions", "quantities", "facts", "evaluator")
_FACT_KEYS = ("A", "B", "C", "D", "controllability", "observability")


def _is_text_tree(obj: Any) -> bool:
    """Strings (or ``None``) in nested lists and string-keyed objects."""
    if obj is None or isinstance(obj, str):
        return True
    if isinstance(obj, list):
        return all(_is_text_tree(v) for v in obj)
    if isinstance(obj, dict):
        return all(isinstance(k, str) and _is_text_tree(v) for k, v in obj.items())
    return False


def _check_payload(payload: dict[str, Any]) -> str | None:
    """What is wrong with a derivation payload, or ``None``."""
    missing = [k for k in _PAYLOAD_KEYS if k not in payload]
    if missing:
        return f"has a payload without {', '.join(missing)}"
    defs = payload["definitions"]
    if not (isinstance(defs, list) and all(
            isinstance(d, list) and len(d) == 2 and all(isinstance(x, str) for x in d) for d in defs)):
        return "has definitions that are not [name, text] pairs"
    quantities = payload["quantities"]
    if not (isinstance(quantities, dict) and set(quantities) == set(QUANTITIES)
            and _is_text_tree(quantities)):
        return "has quantities that are not the closed forms of " + ", ".join(QUANTITIES)
    facts = payload["facts"]
    if not (isinstance(facts, dict) and set(facts) == set(_FACT_KEYS) and _is_text_tree(facts)):
        return "has facts that are not the linear model's " + ", ".join(_FACT_KEYS)
    ev = payload["evaluator"]
    if not (isinstance(ev, str) and ev.startswith("def loop(") and "\ndef outer(" in ev
            and "\ndef checks(" in ev):
        return "has an evaluator that is not the printed loop(), outer() and checks()"
    return None


# ------------------------------------------------------------------------------ the object

def _compile(source: str, *, in_place: bool = False) -> dict[str, Callable]:
    from symdesign.symbolic.numeric import NUMERIC
    namespace: dict[str, Any] = {"numpy": np, **NUMERIC}
    if in_place:
        from symdesign.symbolic.inplace import HELPERS, rewrite
        namespace.update(HELPERS)
        source = rewrite(source)
    exec(compile(source, "<symdesign evaluator>", "exec"), namespace)
    return {"loop": namespace["loop"], "outer": namespace["outer"], "checks": namespace["checks"]}


def _has_array(values: Any) -> bool:
    """Whether ``values`` (a list of numbers and arrays) holds an array of 1 or more dimensions."""
    return any(isinstance(v, np.ndarray) and v.ndim for v in values)


def _round_array(x: Any, digits: int) -> Any:
    arr = np.asarray(x, dtype=float)
    flat = [float(f"{v:.{digits}g}") for v in arr.ravel()]
    return np.array(flat).reshape(arr.shape) if arr.shape else flat[0]


@dataclass
class Derivation:
    """The closed forms of one structure, and their numeric evaluator.

    Build it with :func:`derive`.  Expressions are parsed lazily from the cache, so a
    derivation that is only evaluated never touches SymPy.

    Examples
    --------
    >>> from symdesign.config import Structure
    >>> d = derive(Structure("velocity", "tanh", "settling", "deadbeat", "design", "step"))
    >>> d.quantity("K"), d.expanded("K")
    ([-Fc*lam - Fv + J*wn], [-Fc*lam - Fv + 4*J/Ts])
    """

    structure: Structure
    _stored: dict[str, Any]
    _parsed: dict[str, Any] | None = None
    _functions: dict[str, Callable] | None = None
    _functions_in_place: dict[str, Callable] | None = None

    # -- closed forms
    def _exprs(self) -> dict[str, Any]:
        if self._parsed is None:
            import sympy as sp

            from symdesign.symbolic.expfuncs import SYMPY_FUNCTIONS
            from symdesign.symbolic.symbols import primary_locals
            loc = {**primary_locals(), **SYMPY_FUNCTIONS}
            parse = lambda t: sp.sympify(t, locals=loc)  # noqa: E731
            self._parsed = {
                "definitions": [(name, parse(t)) for name, t in self._stored["definitions"]],
                "quantities": map_text(self._stored["quantities"], parse),
                "facts": map_text(self._stored["facts"], parse),
            }
        return self._parsed

    @property
    def definitions(self) -> list[tuple[str, sp.Expr]]:
        """``(name, expression)`` of the intermediates, in dependency order."""
        return self._exprs()["definitions"]

    def quantity(self, key: str) -> Any:
        """The closed form of ``key`` (one of :data:`QUANTITIES`), possibly in intermediates."""
        if key not in QUANTITIES:
            raise UnknownQuantityError(f"{key!r} is not a design quantity; choose one of "
                                       + ", ".join(QUANTITIES))
        return self._exprs()["quantities"][key]

    @property
    def facts(self) -> dict[str, Any]:
        """Linear model ``A, B, C, D`` and the controllability/observability matrices."""
        return self._exprs()["facts"]

    def expanded(self, key: str) -> Any:
        """``key``'s closed form in the primary symbols only (intermediates substituted)."""
        import sympy as sp
        subs: dict[sp.Symbol, sp.Expr] = {}
        for name, expr in self.definitions:
            subs[sp.Symbol(name, real=True)] = expr.xreplace(subs)
        return map_expressions(self.quantity(key), lambda e: e.xreplace(subs))

    # -- numbers
    def _fns(self, *args: Any) -> dict[str, Callable]:
        """The compiled evaluator; on arrays (one of ``args`` holds one) the one whose
        operations reuse their temporaries (:mod:`symdesign.symbolic.inplace`: the same
        numbers bit for bit, fewer new arrays)."""
        if any(_has_array(a) for a in args):
            if self._functions_in_place is None:
                self._functions_in_place = _compile(self._stored["evaluator"], in_place=True)
            return self._functions_in_place
        if self._functions is None:
            self._functions = _compile(self._stored["evaluator"])
        return self._functions

    def evaluate(self, numbers: dict[str, Any], *, round_digits: int | None = None) -> dict[str, Any]:
        """Evaluate the closed forms at ``numbers`` (primary symbol name -> value or array).

        Missing gains (``Pv``, ``Pp``) are NaN.  With ``round_digits`` the reference's
        coefficients are rounded to that many significant digits before the
        Diophantine solution (the thesis's rounding).

        Raises
        ------
        ParameterError
            The structure's settling rule is ``"exact"`` and ``numbers`` has no
            ``wn_spec`` (``cfg.numbers()`` instead of
            :func:`symdesign.designs.settling.design_numbers`).
        """
        check_wn_spec(self.structure, numbers)
        args = [numbers.get(name, np.nan) for name in self.arguments]
        rnd = None
        if round_digits is not None:
            rnd = functools.partial(_round_array, digits=round_digits)
        with np.errstate(all="ignore"):
            out = self._fns(args)["loop"](*args, round_reference=rnd)
        return out

    def evaluate_outer(self, Np: list, Dp: list, Dr: list) -> dict[str, Any] | None:
        """``N1, Q1, N2, Dc`` from the coefficients of ``Np``, ``Dp``, ``Dr`` (None if not deadbeat)."""
        with np.errstate(all="ignore"):
            return self._fns(Np, Dp, Dr)["outer"](Np, Dp, Dr)

    def evaluate_resultants(self, Np: list, Dp: list, Dr: list) -> dict[str, Any] | None:
        """The resultants ``Res(Np, Dr)`` (``"tracking"``) and ``Res(Np, Dp)`` (``"feedback"``):
        the determinants of the two minimal Sylvester matrices, from their closed forms
        (None if not deadbeat).  Coefficients may be arrays (one row per design)."""
        with np.errstate(all="ignore"):
            return self._fns(Np, Dp, Dr)["checks"](Np, Dp, Dr)

    @property
    def arguments(self) -> tuple[str, ...]:
        """The evaluator's arguments: :data:`ARGUMENTS`, then a described plant's parameters
        beyond ``J, Fc, Fv`` and ``pole_ratio`` (read from the printed ``loop``)."""
        if self.structure.is_rigid:
            return ARGUMENTS
        head = self._stored["evaluator"].split("\n", 1)[0]
        inside = head[len("def loop("):head.index(", round_reference")]
        return tuple(name.strip() for name in inside.split(","))

    @property
    def states(self) -> tuple[str, ...]:
        """The feedback states of ``K``, in ``K``'s order (a described plant); ``()`` for the
        rigid axis."""
        return tuple(self._stored.get("states", ()))

    @property
    def evaluator_source(self) -> str:
        """The printed numeric evaluator (what a new parameter set runs)."""
        return self._stored["evaluator"]

    def to_json(self, *, elementary: bool = True) -> dict[str, Any]:
        """Closed forms as strings that :func:`sympy.sympify` parses back.

        With ``elementary`` the entire functions of :mod:`symdesign.symbolic.expfuncs` are
        written in elementary functions, so no symdesign import is needed to parse.
        """
        from symdesign.symbolic.expfuncs import to_elementary
        conv = (lambda e: str(to_elementary(e))) if elementary else str
        out: dict[str, Any] = {"structure": self.structure.as_dict(),
                               "definitions": {n: conv(e) for n, e in self.definitions}}
        for key in QUANTITIES:
            out[key] = map_expressions(self.quantity(key), conv)
        out["Tf"] = map_expressions(self.quantity("Tf"), conv)
        facts = self.facts
        out["controllability"] = map_expressions(facts["controllability"], conv)
        out["observability"] = map_expressions(facts["observability"], conv)
        out["A"], out["B"] = map_expressions(facts["A"], conv), map_expressions(facts["B"], conv)
        out["C"], out["D"] = map_expressions(facts["C"], conv), map_expressions(facts["D"], conv)
        return out


# ------------------------------------------------------------------------------- derive

_MEMORY: dict[str, Derivation] = {}
#: How many SymPy derivations ran in this process (tests and benchmarks read it).
DERIVATIONS_RUN = {"count": 0}


def derive(structure: Structure, *, use_disk: bool = True) -> Derivation:
    """The derivation of ``structure``, from memory, from disk, or computed and stored.

    Only a miss imports SymPy (it runs :func:`symdesign.symbolic.derivation.payload`).
    An invalid disk entry is discarded with a warning and rebuilt (module docstring).

    Examples
    --------
    >>> from symdesign.config import Structure
    >>> st = Structure("velocity", "omit", "settling", "deadbeat", "design", "step")
    >>> derive(st) is derive(st)
    True
    """
    key = f"{structure.key()}-{source_hash()}"
    if key in _MEMORY:
        return _MEMORY[key]
    path = cache_dir() / f"{key}.json"
    stored = None
    if use_disk:
        stored = read_entry(path, key=key, source=source_hash(), check=_check_payload)
    if stored is None:
        # SymPy, on a miss only.
        from symdesign.symbolic.derivation import payload
        DERIVATIONS_RUN["count"] += 1
        stored = payload(structure)
        if use_disk:
            write_entry(path, key=key, source=source_hash(), payload=stored,
                        sympy=sympy_version(), structure=structure.as_dict())
    d = Derivation(structure=structure, _stored=stored)
    _MEMORY[key] = d
    return d


def clear_memory_cache() -> None:
    """Forget in-memory derivations (the disk cache stays).

    Examples
    --------
    >>> clear_memory_cache()
    """
    _MEMORY.clear()
