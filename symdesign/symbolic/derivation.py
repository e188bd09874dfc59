"""The symbolic derivation of one controller structure, and its cache.

:func:`derive` takes a :class:`~symdesign.config.Structure` (loop, design model,
method, controller, deadbeat model, reference kind, degrees) and returns a
:class:`Derivation`: the closed forms of every design quantity as SymPy expressions in
the primary symbols (:mod:`symdesign.symbolic.symbols`) and a chain of named intermediates,
plus a numeric evaluator printed from those closed forms.

Derivations are cached in memory and on disk, keyed by the structure and by a hash
of the derivation's own source code and SymPy's version.  A new parameter set
therefore never runs SymPy: it evaluates the cached, printed closed forms.  The disk
cache lives in ``$SYMDESIGN_CACHE_DIR``, else ``$XDG_CACHE_HOME/symdesign``, else
``~/.cache/symdesign``.

Examples
--------
>>> from symdesign.config import Structure
>>> d = derive(Structure("velocity", "tanh", "settling", "deadbeat", "design", "step"))
>>> d.quantity("K"), d.expanded("K")
([-Fc*lam - Fv + J*wn], [-Fc*lam - Fv + 4*J/Ts])
>>> out = d.evaluate({"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "lam": 2.0, "T": 0.01,
...                   "Ts": 0.01, "PO": 0.05, "Pv": 50.975, "A": 1.0, "omega": 2.0})
>>> [round(float(x), 5) for x in out["Dp"]]
[1.0, -0.55015, 0.01832]
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from symdesign.config import Structure
from symdesign.symbolic import deadbeat, loops, placement, reference, specs, statespace
from symdesign.symbolic.definitions import Definitions
from symdesign.symbolic.discretize import zoh
from symdesign.symbolic.expfuncs import NUMERIC, SYMPY_FUNCTIONS, to_elementary
from symdesign.symbolic.symbols import PRIMARY, T, primary_locals

__all__ = ["Derivation", "derive", "cache_dir", "source_hash", "QUANTITIES", "ARGUMENTS"]

#: Keys of the closed-form quantities, as in ``symdesign design --json``.
QUANTITIES = ("zeta", "wn", "K", "target", "Tf", "Np", "Dp", "Nr", "Dr", "N1", "Q1", "N2", "Dc")
#: Argument order of the numeric evaluator.
ARGUMENTS = tuple(PRIMARY)
_FORMAT = 1


@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """Hash of the symbolic side's source files and SymPy's version (part of the cache key).

    Every file of :mod:`symdesign.symbolic` counts, in sorted order of its path, so a
    change anywhere in the derivation invalidates the cache.
    """
    h = hashlib.sha256(sp.__version__.encode())
    here = Path(__file__).parent
    for path in sorted(here.rglob("*.py")):
        h.update(path.relative_to(here).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """The on-disk cache folder (see the module docstring)."""
    if os.environ.get("SYMDESIGN_CACHE_DIR"):
        return Path(os.environ["SYMDESIGN_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "symdesign"


# ----------------------------------------------------------------------------- derivation

def _derive_exprs(st: Structure) -> tuple[Definitions, dict[str, Any], dict[str, Any]]:
    """Run the SymPy derivation: definitions, quantities and the linear-model facts."""
    defs = Definitions()
    lm = statespace.linearize(st.loop, st.friction)
    zeta_e, wn_e, _ = specs.loop_specs(st.loop, st.method)
    zeta = None if zeta_e is None else defs.add("zeta_s", zeta_e)
    wn = defs.add("wn", wn_e)
    target = sp.expand(specs.target_polynomial(st.loop, zeta, wn))
    K_state = placement.placement_gains(lm, target)
    # Report K as in the thesis: [K] or [K1 (on v), K2 (on q)].
    K = list(reversed(K_state)) if st.loop == "position" else K_state
    lm_tf = lm if st.deadbeat_model == "design" else statespace.linearize(st.loop, "omit")
    num, den = loops.closed_loop(lm_tf, K_state)
    if len(num) != 1 or sp.simplify(num[0] - den[-1]) != 0:
        raise AssertionError(f"closed loop is expected to have unit DC gain, got {num}/{den}")
    n = len(den) - 1
    a = [defs.add(f"a{n - 1 - k}", c) for k, c in enumerate(den[1:])]
    zdefs, Np_e, Dp_e = zoh(a[-1], a, T)
    defs.extend(zdefs)
    # The deadbeat closed forms are written in Np_k, Dp_k: define them even when atomic.
    Np = [Np_e[0]] + [defs.add(f"Np_{k}", Np_e[k], force=True) for k in range(1, n + 1)]
    Dp = [Dp_e[0]] + [defs.add(f"Dp_{k}", Dp_e[k], force=True) for k in range(1, n + 1)]
    Nr_e, Dr_e = reference.internal_model(st.reference)
    Nr = [defs.add(f"Nr_{k}", c) for k, c in enumerate(Nr_e)]
    Dr = [Dr_e[0]] + [defs.add(f"Dr_{k}", c) for k, c in enumerate(Dr_e) if k > 0]
    quantities: dict[str, Any] = {
        "zeta": zeta_e, "wn": wn_e, "K": K,
        "target": {"den": sp.Poly(target, sp.Symbol("s")).all_coeffs()},
        "Tf": {"num": num, "den": den},
        "Np": Np, "Dp": Dp, "Nr": Nr, "Dr": Dr,
        "N1": None, "Q1": None, "N2": None, "Dc": None,
    }
    if st.controller == "deadbeat":
        N1, Q1, N2, Dc = deadbeat.deadbeat_polynomials(
            n, len(Dr) - 1, tracking_degrees=st.tracking_degrees,
            feedback_degrees=st.feedback_degrees)
        # Coefficients that are constants (Dr of a step, say) enter as numbers.
        consts = {sp.Symbol(f"Dr_{k}", real=True): c for k, c in enumerate(Dr) if k and c.is_Atom
                  and not isinstance(c, sp.Symbol)}
        for key, poly in zip(("N1", "Q1", "N2", "Dc"), (N1, Q1, N2, Dc)):
            quantities[key] = [sp.factor(sp.cancel(c.xreplace(consts))) for c in poly]
    ctrb = statespace.controllability(st.loop, st.friction)
    obsv = statespace.observability(st.loop, st.friction)
    facts = {
        "A": lm.A, "B": lm.B, "C": lm.C, "D": lm.D,
        "controllability": {"matrix": ctrb.matrix, "determinant": ctrb.determinant,
                            "condition": ctrb.condition, "rank": sp.Integer(ctrb.rank)},
        "observability": {"matrix": obsv.matrix, "determinant": obsv.determinant,
                          "condition": obsv.condition, "rank": sp.Integer(obsv.rank)},
    }
    return defs, quantities, facts


def _map(obj: Any, fn: Callable[[sp.Basic], Any]) -> Any:
    """Apply ``fn`` to every expression inside nested lists/dicts (``None`` kept)."""
    if obj is None:
        return None
    if isinstance(obj, dict):
        return {k: _map(v, fn) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_map(v, fn) for v in obj]
    if isinstance(obj, sp.MatrixBase):
        return [[fn(sp.sympify(e)) for e in obj.row(i)] for i in range(obj.rows)]
    return fn(sp.sympify(obj))


# ------------------------------------------------------------------------ numeric evaluator

class _Printer(NumPyPrinter):
    def __init__(self):
        super().__init__({"allow_unknown_functions": True, "fully_qualified_modules": True})


def _evaluator_source(defs: Definitions, quantities: dict[str, Any], facts: dict[str, Any]) -> str:
    """Python source of ``loop(...)`` and ``outer(...)`` evaluating the closed forms."""
    pr = _Printer()
    code = lambda e: pr.doprint(sp.sympify(e))  # noqa: E731
    lines = [f"def loop({', '.join(ARGUMENTS)}, round_reference=None):"]
    for sym, expr in defs.items:
        lines.append(f"    {sym.name} = {code(expr)}")
        if sym.name.startswith(("Dr_", "Nr_")):
            lines.append(f"    if round_reference is not None: {sym.name} = round_reference({sym.name})")
    def lst(v):
        return "[" + ", ".join(code(e) for e in v) + "]"
    zeta = "None" if quantities["zeta"] is None else code(quantities["zeta"])
    ctrb = code(facts["controllability"]["determinant"])
    obsv = code(facts["observability"]["determinant"])
    lines.append("    return {")
    lines.append(f"        'zeta': {zeta}, 'wn': {code(quantities['wn'])}, 'K': {lst(quantities['K'])},")
    lines.append(f"        'target': {lst(quantities['target']['den'])},")
    lines.append(f"        'Tf_num': {lst(quantities['Tf']['num'])}, 'Tf_den': {lst(quantities['Tf']['den'])},")
    for key in ("Np", "Dp", "Nr", "Dr"):
        lines.append(f"        '{key}': {lst(quantities[key])},")
    lines.append(f"        'ctrb_det': {ctrb}, 'obsv_det': {obsv},")
    for mat in ("A", "B", "C", "D"):
        rows = ", ".join(lst(list(facts[mat].row(i))) for i in range(facts[mat].rows))
        lines.append(f"        '{mat}': [{rows}],")
    lines.append("    }")
    lines.append("")
    lines.append("def outer(Np, Dp, Dr):")
    if quantities["N1"] is None:
        lines.append("    return None")
    else:
        for name, v in (("Np", quantities["Np"]), ("Dp", quantities["Dp"]), ("Dr", quantities["Dr"])):
            for k in range(1, len(v)):
                lines.append(f"    {name}_{k} = {name}[{k}]")
        lines.append("    return {" + ", ".join(
            f"'{key}': {lst(quantities[key])}" for key in ("N1", "Q1", "N2", "Dc")) + "}")
    return "\n".join(lines) + "\n"


def _compile(source: str) -> dict[str, Callable]:
    namespace: dict[str, Any] = {"numpy": np, **NUMERIC}
    exec(compile(source, "<symdesign evaluator>", "exec"), namespace)
    return {"loop": namespace["loop"], "outer": namespace["outer"]}


# ------------------------------------------------------------------------------ the object

@dataclass
class Derivation:
    """The closed forms of one structure, and their numeric evaluator.

    Build it with :func:`derive`.  Expressions are parsed lazily from the cache, so a
    derivation that is only evaluated never touches SymPy.
    """

    structure: Structure
    _stored: dict[str, Any]
    _parsed: dict[str, Any] | None = None
    _functions: dict[str, Callable] | None = None

    # -- closed forms
    def _exprs(self) -> dict[str, Any]:
        if self._parsed is None:
            loc = {**primary_locals(), **SYMPY_FUNCTIONS}
            parse = lambda t: sp.sympify(t, locals=loc)  # noqa: E731
            self._parsed = {
                "definitions": [(name, parse(t)) for name, t in self._stored["definitions"]],
                "quantities": _map_text(self._stored["quantities"], parse),
                "facts": _map_text(self._stored["facts"], parse),
            }
        return self._parsed

    @property
    def definitions(self) -> list[tuple[str, sp.Expr]]:
        """``(name, expression)`` of the intermediates, in dependency order."""
        return self._exprs()["definitions"]

    def quantity(self, key: str) -> Any:
        """The closed form of ``key`` (one of :data:`QUANTITIES`), possibly in intermediates."""
        return self._exprs()["quantities"][key]

    @property
    def facts(self) -> dict[str, Any]:
        """Linear model ``A, B, C, D`` and the controllability/observability matrices."""
        return self._exprs()["facts"]

    def expanded(self, key: str) -> Any:
        """``key``'s closed form in the primary symbols only (intermediates substituted)."""
        subs: dict[sp.Symbol, sp.Expr] = {}
        for name, expr in self.definitions:
            subs[sp.Symbol(name, real=True)] = expr.xreplace(subs)
        return _map(self.quantity(key), lambda e: e.xreplace(subs))

    # -- numbers
    def _fns(self) -> dict[str, Callable]:
        if self._functions is None:
            self._functions = _compile(self._stored["evaluator"])
        return self._functions

    def evaluate(self, numbers: dict[str, Any], *, round_digits: int | None = None) -> dict[str, Any]:
        """Evaluate the closed forms at ``numbers`` (primary symbol name -> value or array).

        Missing gains (``Pv``, ``Pp``) are NaN.  With ``round_digits`` the reference's
        coefficients are rounded to that many significant digits before the
        Diophantine solution (the thesis's rounding).
        """
        args = [numbers.get(name, np.nan) for name in ARGUMENTS]
        rnd = None
        if round_digits is not None:
            rnd = functools.partial(_round_array, digits=round_digits)
        with np.errstate(all="ignore"):
            out = self._fns()["loop"](*args, round_reference=rnd)
        return out

    def evaluate_outer(self, Np: list, Dp: list, Dr: list) -> dict[str, Any] | None:
        """``N1, Q1, N2, Dc`` from the coefficients of ``Np``, ``Dp``, ``Dr`` (None if not deadbeat)."""
        with np.errstate(all="ignore"):
            return self._fns()["outer"](Np, Dp, Dr)

    @property
    def evaluator_source(self) -> str:
        """The printed numeric evaluator (what a new parameter set runs)."""
        return self._stored["evaluator"]

    def to_json(self, *, elementary: bool = True) -> dict[str, Any]:
        """Closed forms as strings that :func:`sympy.sympify` parses back.

        With ``elementary`` the entire functions of :mod:`symdesign.symbolic.expfuncs` are
        written in elementary functions, so no symdesign import is needed to parse.
        """
        conv = (lambda e: str(to_elementary(e))) if elementary else str
        out: dict[str, Any] = {"structure": asdict(self.structure),
                               "definitions": {n: conv(e) for n, e in self.definitions}}
        for key in QUANTITIES:
            out[key] = _map(self.quantity(key), conv)
        out["Tf"] = _map(self.quantity("Tf"), conv)
        facts = self.facts
        out["controllability"] = _map(facts["controllability"], conv)
        out["observability"] = _map(facts["observability"], conv)
        out["A"], out["B"] = _map(facts["A"], conv), _map(facts["B"], conv)
        out["C"], out["D"] = _map(facts["C"], conv), _map(facts["D"], conv)
        return out


def _map_text(obj: Any, parse: Callable[[str], Any]) -> Any:
    if obj is None:
        return None
    if isinstance(obj, dict):
        return {k: _map_text(v, parse) for k, v in obj.items()}
    if isinstance(obj, list):
        if obj and isinstance(obj[0], list):
            return sp.Matrix([[parse(t) for t in row] for row in obj])
        return [parse(t) for t in obj]
    return parse(obj)


def _round_array(x: Any, digits: int) -> Any:
    arr = np.asarray(x, dtype=float)
    flat = [float(f"{v:.{digits}g}") for v in arr.ravel()]
    return np.array(flat).reshape(arr.shape) if arr.shape else flat[0]


def _store(defs: Definitions, quantities: dict[str, Any], facts: dict[str, Any]) -> dict[str, Any]:
    facts_plain = {
        k: (_map(v, sp.srepr) if not isinstance(v, dict) else
            {kk: (_map(vv, sp.srepr)) for kk, vv in v.items()})
        for k, v in facts.items()
    }
    return {
        "definitions": [[sym.name, sp.srepr(expr)] for sym, expr in defs.items],
        "quantities": _map(quantities, sp.srepr),
        "facts": facts_plain,
        "evaluator": _evaluator_source(defs, quantities, facts),
    }


_MEMORY: dict[str, Derivation] = {}
#: How many SymPy derivations ran in this process (tests and benchmarks read it).
DERIVATIONS_RUN = {"count": 0}


def derive(structure: Structure, *, use_disk: bool = True) -> Derivation:
    """The derivation of ``structure``, from memory, from disk, or computed and stored."""
    key = f"{structure.key()}-{source_hash()}"
    if key in _MEMORY:
        return _MEMORY[key]
    path = cache_dir() / f"{key}.json"
    stored = None
    if use_disk and path.is_file():
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            if data.get("format") == _FORMAT and data.get("key") == key:
                stored = data["payload"]
        except (OSError, ValueError, KeyError):
            stored = None
    if stored is None:
        DERIVATIONS_RUN["count"] += 1
        defs, quantities, facts = _derive_exprs(structure)
        stored = _store(defs, quantities, facts)
        if use_disk:
            _write_atomic(path, json.dumps({"format": _FORMAT, "key": key, "sympy": sp.__version__,
                                            "structure": asdict(structure), "payload": stored},
                                           sort_keys=True, indent=1))
    d = Derivation(structure=structure, _stored=stored)
    _MEMORY[key] = d
    return d


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and rename; failures are ignored
    (the cache is an optimisation, never a requirement)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError:
        pass


def clear_memory_cache() -> None:
    """Forget in-memory derivations (the disk cache stays)."""
    _MEMORY.clear()
