"""The law printed operation by operation, for ``[codegen]`` precision and realization.

With ``precision = "float"`` the Python module must round every operation to binary32
exactly where the C does, and with ``realization = "delta"`` the outer law is a
state-space form (:mod:`~symdesign.codegen.realization`).  Both need the same
operations, in the same order, in both languages — which SymPy's printers do not give
(they order terms by the spelling of the symbols, and the spellings differ).  This
module writes each expression as a small tree over neutral names, folds sums and
products left to right, and prints the one tree in both languages: plain in C (whose
left-to-right evaluation is that fold) and in Python with ``_f(...)`` (round to
binary32) around every operation when the precision is float.

The inner law's expressions are :class:`~symdesign.designs.inner_loop.InnerLoop`'s,
built on neutral symbols; the friction compensation's are written here as trees, the
same law as :func:`~symdesign.codegen.printing.compensation_terms` (the math library's
``tanh``, ``sin``, ``cos``: ``tanhf`` ... in float C, ``_f(math.tanh(...))`` in Python).
The default (``double``, ``direct``) never comes here: its files are printed by
:mod:`~symdesign.codegen.printing` as they always were.

Examples
--------
>>> spec = {"name": "v", "loop": "velocity", "controller": "deadbeat", "T": 0.01,
...         "Ti": 0.0005, "N1": [2.0], "N2": [1.0, 0.5], "Dc": [1.0, 0.25], "K": [0.3],
...         "Pv": 50.0, "Pp": None, "u_max": None, "c_max": None, "precision": "float"}
>>> ctx = embedded_context(spec, "python")
>>> ctx["outer"]
'_f(_f(_f(_f(self.N1_0*r) - _f(self.N2_0*y)) - _f(self.N2_1*self._y1)) - _f(self.Dc_1*self._c1))'
>>> embedded_context(spec, "c")["outer"]
'v_N1_0*r - v_N2_0*y - v_N2_1*s->y1 - v_Dc_1*s->c1'
>>> comp = {"feedforward": "reference", "shape": "tanh", "estimator": "none", "Fc": 0.28, "lam": 100.0}
>>> ctx = embedded_context({**spec, "compensation": comp}, "c")
>>> ctx["comp"]["s_ff"], ctx["inner"]["u"]
('tanhf(v_lam*rv)', 's->w - v_K_0*v + v_Fc*s_ff')
"""

from __future__ import annotations

from typing import Any

from symdesign.codegen.lazy import sympy as sp
from symdesign.codegen.printing import compensation_constants, compensation_fields, number
from symdesign.codegen.realization import (
    delta_coefficients,
    float_literal,
    precision,
    realization,
    stored_value,
)
from symdesign.designs.inner_loop import InnerLoop

__all__ = ["embedded_context", "is_default", "state_fields", "constant_values"]

# A tiny expression tree: ("sym", name) | ("num", x) | ("neg", e) | ("add", [(sign, e), ...])
# | ("mul", [e, ...]) | ("call", "tanh" | "sin" | "cos", e); names are neutral: constants are
# "k:NAME", state "s:NAME", inputs bare.


def is_default(spec: dict[str, Any]) -> bool:
    """Whether ``spec`` has the default precision and realization (printed as always)."""
    return precision(spec) == "double" and realization(spec) == "direct"


def _delta(spec: dict[str, Any]) -> bool:
    return realization(spec) == "delta" and spec["controller"] != "pole_placement"


def constant_values(spec: dict[str, Any]) -> list[tuple[str, float]]:
    """``(name, value)`` of every constant the law uses, values as designed (unrounded)."""
    out: list[tuple[str, float]] = []
    if _delta(spec):
        d = delta_coefficients(spec["N1"], spec["N2"], spec["Dc"])
        out += [(f"n1_{i}", float(x)) for i, x in enumerate(d["n1"])]
        out += [(f"n2_{i}", float(x)) for i, x in enumerate(d["n2"])]
        out += [(f"Dc_{i}", c) for i, c in enumerate(spec["Dc"]) if i > 0]
    else:
        out += [(f"N1_{i}", c) for i, c in enumerate(spec["N1"])]
        out += [(f"N2_{i}", c) for i, c in enumerate(spec["N2"])]
        out += [(f"Dc_{i}", c) for i, c in enumerate(spec["Dc"]) if i > 0]
    out += [(f"K_{i}", k) for i, k in enumerate(spec["K"])]
    out += [("Pv", spec["Pv"]), ("Ti", spec["Ti"])]
    if spec.get("Pp") is not None:
        out.append(("Pp", spec["Pp"]))
    # the compensation's, as printing.py writes them (repr of the double: read back exactly)
    return out + [(n, float(text)) for n, text in compensation_constants(spec)]


def state_fields(spec: dict[str, Any]) -> list[str]:
    """The state: the outer law's memory, then ``w``, then the compensation's states.

    Direct form: the past samples ``r1, r2, ...``, ``y1, ...``, ``c1, ...``.  Delta form:
    for ``r`` and ``y`` the last sample and its last differences (``y1, dy1, d2y1, ...``,
    as many as ``N2`` has past terms), for ``c`` its past samples.
    """
    if _delta(spec):
        return (_diff_fields("r", len(spec["N1"])) + _diff_fields("y", len(spec["N2"]))
                + [f"c{i}" for i in range(1, len(spec["Dc"]))] + ["w"] + compensation_fields(spec))
    return ([f"r{i}" for i in range(1, len(spec["N1"]))]
            + [f"y{i}" for i in range(1, len(spec["N2"]))]
            + [f"c{i}" for i in range(1, len(spec["Dc"]))] + ["w"] + compensation_fields(spec))


class _Lang:
    """How one language spells names, numbers and rounded operations."""

    def __init__(self, spec: dict[str, Any], lang: str):
        self.name, self.lang = spec["name"], lang
        self.f32 = precision(spec) == "float"

    def sym(self, s: str) -> str:
        kind, _, name = s.partition(":")
        if not name:
            return s
        if self.lang == "c":
            return f"{self.name}_{name}" if kind == "k" else f"s->{name}"
        return f"self.{name}" if kind == "k" else f"self._{name}"

    def num(self, x: float) -> str:
        if self.f32:
            return float_literal(x) if self.lang == "c" else repr(stored_value(x, "float"))
        return number(x)

    def op(self, text: str) -> str:
        """One operation's result: rounded to binary32 in Python with float precision."""
        return f"_f({text})" if self.f32 and self.lang == "python" else text

    @property
    def zero(self) -> str:
        """The literal zero of the number type (``0.0f`` in float C)."""
        return "0.0f" if self.f32 and self.lang == "c" else "0.0"

    def call(self, fn: str, arg: str) -> str:
        """``fn(arg)`` from the math library: ``tanhf``, ``sinf``, ... in float C (the
        Python mirror rounds ``math.fn``'s binary64 result to binary32)."""
        if self.lang == "c":
            return f"{fn}f({arg})" if self.f32 else f"{fn}({arg})"
        return self.op(f"math.{fn}({arg})")

    def sgn(self, x: str) -> str:
        """``sgn(x)``: ``-1``, ``0`` or ``1`` (exact in every number type)."""
        z = self.zero
        if self.lang == "c":
            return f"({'float' if self.f32 else 'double'})(({x} > {z}) - ({x} < {z}))"
        return f"(({x} > {z}) - ({x} < {z}))"

    def zero_inside(self, x: str, bound: str, value: str) -> str:
        """``0`` while ``-bound < x < bound``, else ``value``."""
        if self.lang == "c":
            return f"({x} > -{bound} && {x} < {bound}) ? {self.zero} : {value}"
        return f"0.0 if -{bound} < {x} < {bound} else {value}"

    def same_sign(self, a: str, b: str) -> str:
        """Whether ``a`` and ``b`` are both positive or both negative."""
        z, both, either = self.zero, *((" && ", " || ") if self.lang == "c" else (" and ", " or "))
        return f"({a} > {z}{both}{b} > {z}){either}({a} < {z}{both}{b} < {z})"


def _print(e, L: _Lang, top: bool = True) -> str:
    """``e`` in the language ``L``; ``top``: no parentheses needed around it."""
    kind = e[0]
    if kind == "sym":
        return L.sym(e[1])
    if kind == "num":
        return L.num(e[1])
    if kind == "neg":
        inner = _print(e[1], L, top=False)
        return f"-{inner}"
    if kind == "call":
        return L.call(e[1], _print(e[2], L))
    if kind == "mul":
        acc = _print(e[1][0], L, top=False)
        for f in e[1][1:]:
            factor = _print(f, L, top=False)
            if f[0] == "mul" and not (L.f32 and L.lang == "python"):
                factor = f"({factor})"          # a*(b*c), not the fold (a*b)*c
            acc = L.op(f"{acc}*{factor}")
        return acc
    # add: fold left; C's a - b + c is (a - b) + c, the same fold
    (s0, t0), rest = e[1][0], e[1][1:]
    acc = _print(t0, L, top=False)
    if s0 < 0:
        acc = f"-{acc}"
    for sign, t in rest:
        acc = L.op(f"{acc} {'+' if sign > 0 else '-'} {_print(t, L, top=False)}")
    if not top and not (L.f32 and L.lang == "python"):
        return f"({acc})"
    return acc


def _from_sympy(expr) -> tuple:
    """A SymPy expression over neutral symbols as a tree, in SymPy's argument order."""
    if expr.is_Symbol:
        return ("sym", expr.name)
    if expr.is_Number:
        return ("num", float(expr))
    if expr.is_Add:
        terms = []
        for t in expr.args:
            coeff, rest = t.as_coeff_Mul()
            if coeff < 0:
                terms.append((-1, _from_sympy(-t)))
            else:
                terms.append((1, _from_sympy(t)))
        return ("add", terms)
    if expr.is_Mul:
        coeff, rest = expr.as_coeff_Mul()
        if coeff == -1:
            return ("neg", _from_sympy(rest))
        return ("mul", [_from_sympy(a) for a in expr.args])
    raise ValueError(f"the law has a term {expr} that the ordered printer does not write")


def _inner(spec: dict[str, Any]) -> dict[str, tuple]:
    sym = sp.Symbol
    position = spec["loop"] == "position"
    law = InnerLoop(loop=spec["loop"], K=tuple(sym(f"k:K_{i}") for i in range(len(spec["K"]))),
                    Pv=sym("k:Pv"), Pp=sym("k:Pp") if position else None, Ti=sym("k:Ti"),
                    states=tuple(spec.get("states", ())))
    c, q, v, w = sym("c"), sym("q"), sym("v"), sym("s:w")
    u = _from_sympy(law.state_force(w, {s: sym(s) for s in law.feedback_states}))
    comp = spec.get("compensation")
    if comp is not None:
        u = ("add", (list(u[1]) if u[0] == "add" else [(1, u)]) + _compensation_force(comp))
    return {"rv": _from_sympy(law.velocity_demand(c, q)), "u": u,
            "dw": _from_sympy(law.integrator_increment(sym("rv"), v))}


# ---------------------------------------------------------------- friction compensation
# The same law as printing.py's compensation_terms (docs/compensation.md), as trees, so that
# the float C and its Python mirror do the same operations in the same order.

def _s(name: str) -> tuple:
    return ("sym", name)


def _compensation_force(comp: dict[str, Any]) -> list[tuple[int, tuple]]:
    """The terms the compensation adds to ``u*``: ``(Fc [+ dfc]) s_ff`` and ``d_hat``."""
    terms: list[tuple[int, tuple]] = []
    if comp["feedforward"] != "none":
        fc = _s("k:Fc")
        if comp["estimator"] == "adaptive":
            fc = ("add", [(1, fc), (1, _s("s:dfc"))])
        terms.append((1, ("mul", [fc, _s("s_ff")])))
    if comp["estimator"] == "observer":
        terms.append((1, _s("d_hat")))
    return terms


def _trajectory_velocity(comp: dict[str, Any]) -> tuple:
    """``v_ref`` at ``t = Ti (n + lead)``: ``ff_A``, ``ff_A t``, ``ff_A sin(ff_omega t)``, ..."""
    tr = comp["trajectory"]
    if tr["form"] == "constant":
        return _s("k:ff_A")
    t = ("mul", [_s("k:Ti"), ("add", [(1, _s("s:n")), (1, _s("k:ff_lead"))])])
    if tr["form"] == "ramp":
        return ("mul", [_s("k:ff_A"), t])
    return ("mul", [_s("k:ff_A"), ("call", tr["form"], ("mul", [_s("k:ff_omega"), t]))])


def _compensation_terms(spec: dict[str, Any], L: _Lang) -> dict[str, str | None]:
    """The template's ``comp`` lines (as :func:`~symdesign.codegen.printing.compensation_terms`
    names them), printed operation by operation."""
    comp = spec["compensation"]
    out: dict[str, str | None] = {"s_ff": None, "d_hat": None, "dfc": None, "p": None,
                                  "dfc_floor": None, "slipping": None, "sv": None,
                                  "v_ref": None, "n_step": None}
    ff = comp["feedforward"]
    if ff == "trajectory":
        out["v_ref"] = _print(_trajectory_velocity(comp), L)
        if "n" in compensation_fields(spec):
            out["n_step"] = L.sym("s:n")
    if ff != "none":
        x = {"reference": "rv", "measured": "v", "trajectory": "v_ref"}[ff]
        if comp["shape"] == "tanh":
            shape = _print(("call", "tanh", ("mul", [_s("k:lam"), _s(x)])), L)
        else:
            shape = L.sgn(x)
        if ff == "measured":
            shape = L.zero_inside("v", L.sym("k:deadzone"), shape)
        out["s_ff"] = shape
    if comp["estimator"] == "adaptive":
        v, v1 = _s("v"), _s("s:v1")
        friction = ("mul", [_s("sv"), ("add", [
            (1, _s("s:u1")),
            (-1, ("mul", [_s("k:Fv_half"), ("add", [(1, v), (1, v1)])])),
            (-1, ("mul", [_s("k:J_Ti"), ("add", [(1, v), (-1, v1)])]))])])
        step = ("mul", [_s("k:Ti"), _s("k:gamma"),
                        ("add", [(1, friction), (-1, _s("k:Fc")), (-1, _s("s:dfc"))])])
        out["dfc"] = _print(("add", [(1, _s("s:dfc")), (1, step)]), L)
        out["dfc_floor"] = f"-{L.sym('k:Fc')}"
        out["sv"] = L.sgn("v")
        out["slipping"] = L.same_sign(L.sym("s:v1"), "v")
    if comp["estimator"] == "observer":
        v = _s("v")
        out["d_hat"] = _print(("add", [(1, _s("s:p")), (-1, ("mul", [_s("k:obs_gain"), v]))]), L)
        out["p"] = _print(("mul", [_s("k:obs_beta"), ("add", [
            (1, _s("u")), (-1, ("mul", [_s("k:Fv"), v])), (-1, _s("d_hat"))])]), L)
    return out

# ---------------------------------------------------------------- end of friction compensation


def _prod(k: str, x: str) -> tuple:
    return ("mul", [("sym", k), ("sym", x)])


def _outer_direct(spec: dict[str, Any]) -> tuple:
    terms = [(1, _prod(f"k:N1_{i}", "r" if i == 0 else f"s:r{i}")) for i in range(len(spec["N1"]))]
    terms += [(-1, _prod(f"k:N2_{i}", "y" if i == 0 else f"s:y{i}")) for i in range(len(spec["N2"]))]
    terms += [(-1, _prod(f"k:Dc_{i}", f"s:c{i}")) for i in range(1, len(spec["Dc"]))]
    return ("add", terms)


def _diff_fields(x: str, n: int) -> list[str]:
    """``x1, dx1, d2x1, ...``: the last sample and its last differences (``n - 1`` in all)."""
    return ([f"{x}1", f"d{x}1"] + [f"d{j}{x}1" for j in range(2, n - 1)])[:max(n - 1, 0)]


def _diff_names(x: str, n: int) -> list[str]:
    """The differences of this sample: ``x, dx, d2x, ...`` (``Delta^j x``, ``j < n``)."""
    return [x if j == 0 else ("d" + x if j == 1 else f"d{j}{x}") for j in range(n)]


def _outer_delta(spec: dict[str, Any], L: _Lang) -> tuple[list[str], str, list[str]]:
    """The differences (``dy = y - y1``, ``d2y = dy - dy1``, ...), ``c``, the state updates."""
    real = "float" if L.f32 else "double"
    pre, post, terms = [], [], []
    for x, key, sign in (("r", "n1", 1), ("y", "n2", -1)):
        n = len(spec["N1" if x == "r" else "N2"])
        now, last = _diff_names(x, n), _diff_fields(x, n)
        for j in range(1, n):
            diff = _print(("add", [(1, ("sym", now[j - 1])), (-1, ("sym", f"s:{last[j - 1]}"))]), L)
            pre.append(f"const {real} {now[j]} = {diff};" if L.lang == "c" else f"{now[j]} = {diff}")
        for j in range(n - 1):
            post.append(f"s->{last[j]} = {now[j]};" if L.lang == "c" else f"self._{last[j]} = {now[j]}")
        terms += [(sign, _prod(f"k:{key}_{j}", now[j])) for j in range(n)]
    terms += [(-1, _prod(f"k:Dc_{i}", f"s:c{i}")) for i in range(1, len(spec["Dc"]))]
    for i in range(len(spec["Dc"]) - 1, 0, -1):
        src = "c" if i == 1 else L.sym(f"s:c{i - 1}")
        post.append(f"s->c{i} = {src};" if L.lang == "c" else f"self._c{i} = {src}")
    return pre, _print(("add", terms), L), post


def _shifts_direct(spec: dict[str, Any], lang: str) -> list[str]:
    lines = []
    for var, n in (("r", len(spec["N1"])), ("y", len(spec["N2"])), ("c", len(spec["Dc"]))):
        for i in range(n - 1, 0, -1):
            src = var if i == 1 else (f"s->{var}{i - 1}" if lang == "c" else f"self._{var}{i - 1}")
            lines.append(f"s->{var}{i} = {src};" if lang == "c" else f"self._{var}{i} = {src}")
    return lines


def embedded_context(spec: dict[str, Any], lang: str) -> dict[str, Any]:
    """The template variables that precision and realization replace (non-default specs)."""
    L = _Lang(spec, lang)
    f32 = L.f32
    real = "float" if f32 else "double"
    inner = _inner(spec)
    w_next = ("add", [(1, ("sym", "s:w")), (1, inner["dw"])])
    ctx: dict[str, Any] = {
        "real": real, "zero": L.zero, "one": "1.0f" if (f32 and lang == "c") else "1.0", "f32": f32,
        "constants": [(n, L.num(x)) for n, x in constant_values(spec)],
        "state": state_fields(spec),
        "inner": {k: _print(v, L) for k, v in inner.items()},
    }
    if spec.get("compensation") is not None:
        ctx["comp"] = _compensation_terms(spec, L)
    ctx["w_update"] = (f"s->w = {_print(w_next, L)};" if lang == "c"
                       else f"self._w = {_print(w_next, L)}")
    if _delta(spec):
        pre, outer, lines = _outer_delta(spec, L)
        ctx.update({"outer_pre": pre, "outer": outer,
                    "outer_shift_c" if lang == "c" else "outer_shift_py": lines})
    else:
        ctx.update({"outer": _print(_outer_direct(spec), L),
                    "outer_shift_c" if lang == "c" else "outer_shift_py": _shifts_direct(spec, lang)})
    for key in ("u_max", "c_max"):
        if spec[key] is not None:
            ctx[key] = L.num(spec[key])
    if f32:
        ctx["T_define"] = float_literal(spec["T"])
        ctx["Ti_define"] = float_literal(spec["Ti"])
    return ctx
