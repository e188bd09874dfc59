"""The text of a plant's equations of motion: its grammar, read without evaluating it.

A plant described as data (:mod:`symdesign.config.plant_description`) writes each
equation as ``lhs = rhs`` in Python's arithmetic syntax.  This module reads one side
with :func:`ast.parse` (which builds a syntax tree and runs nothing) and accepts only

- numbers, names, ``+ - * / **`` and unary ``-``/``+``;
- calls of the functions in :data:`FUNCTIONS` by their bare name, with positional
  arguments only;
- ``diff(x, t)`` and ``diff(x, t, n)`` (``n`` a whole number >= 1) of a state ``x``;
- ``friction(v)`` of one state ``v``: the design friction model's force at ``v``.

Everything else (attributes, subscripts, strings, keywords, lambdas, comparisons, ``^``)
is refused with a message naming it.  The symbolic side parses the same text with SymPy
only after these checks, with a namespace that holds exactly these names, so no text of
a configuration is ever run as Python.

:func:`compile_side` turns a checked side into a plain function of numbers (the numeric
twin's linearization takes it): it walks the same checked tree once and builds one
closure per node -- arithmetic on whatever numbers it is given (floats, or complex
numbers for a complex-step derivative), the functions from a mapping the caller passes
(:data:`REAL_FUNCTIONS` by default), ``diff`` and ``friction`` by callbacks.  Nothing
is handed to ``eval`` or ``compile``.

Examples
--------
>>> lhs, rhs = split_equation("J*diff(q, t, 2) = u - Fv*v - friction(v)", "plant.equations[0]")
>>> read_side(rhs, "plant.equations[0]").names
('Fv', 'u', 'v')
>>> read_side(lhs, "plant.equations[0]").derivatives
(('q', 2),)
>>> force = compile_side(rhs, "plant.equations[0]")
>>> force(SideValues({"u": 2.0, "Fv": 0.5, "v": 2.0}, diff=lambda x, n: 0.0,
...                  friction=lambda v: 0.25))
0.75
>>> read_side("q.real", "plant.outputs[0]")
Traceback (most recent call last):
...
symdesign.errors.ConfigError: plant.outputs[0] = 'q.real': attribute access '.real' is not allowed; ...
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from symdesign.errors import ConfigError

__all__ = ["FUNCTIONS", "RESERVED", "MAX_EQUATION_CHARS", "SideNames", "split_equation", "read_side",
           "REAL_FUNCTIONS", "SideValues", "compile_side"]

#: The elementary functions an equation may call (SymPy's names).
FUNCTIONS = ("sin", "cos", "tan", "sinh", "cosh", "tanh", "atan", "exp", "log", "sqrt", "Abs", "sign")
#: Names with a fixed meaning in an equation: time, the derivative, the friction force.
RESERVED = ("t", "diff", "friction", *FUNCTIONS)
#: The longest equation text read (an equation of motion is a line).
MAX_EQUATION_CHARS = 2000

_OPERATORS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_REFUSED = {ast.BitXor: "'^' (write powers as '**')", ast.FloorDiv: "'//'", ast.Mod: "'%'",
            ast.MatMult: "'@'", ast.BitAnd: "'&'", ast.BitOr: "'|'", ast.LShift: "'<<'",
            ast.RShift: "'>>'"}


@dataclass(frozen=True)
class SideNames:
    """What one side of an equation names, each sorted and without repeats.

    ``names`` are the free names (states, input, parameters, ``t``), not the functions;
    ``derivatives`` the pairs ``(state, order)`` of its ``diff`` calls; ``friction`` the
    states its ``friction`` calls take.
    """

    names: tuple[str, ...]
    derivatives: tuple[tuple[str, int], ...]
    friction: tuple[str, ...]


def split_equation(text: object, where: str) -> tuple[str, str]:
    """``(lhs, rhs)`` of ``"lhs = rhs"``, or :class:`ConfigError` naming ``where``."""
    if not isinstance(text, str):
        raise ConfigError(f"{where} = {text!r} must be a string 'lhs = rhs', such as "
                          "'J*diff(q, t, 2) = u - Fv*v - friction(v)'")
    if len(text) > MAX_EQUATION_CHARS:
        raise ConfigError(f"{where} has {len(text)} characters, more than the {MAX_EQUATION_CHARS} "
                          "an equation may have")
    parts = text.split("=")
    if len(parts) != 2 or any(op in text for op in ("<=", ">=", "!=")):
        raise ConfigError(f"{where} = {text!r} must have exactly one '=' between its two sides "
                          "(for example 'J*diff(q, t, 2) = u - Fv*v')")
    lhs, rhs = (p.strip() for p in parts)
    if not lhs or not rhs:
        raise ConfigError(f"{where} = {text!r} has an empty side; write 'lhs = rhs'")
    return lhs, rhs


def read_side(text: str, where: str) -> SideNames:
    """The names, derivatives and friction sites of one side, checked against the grammar.

    Raises
    ------
    ConfigError
        The text is not an arithmetic expression of the grammar (the module docstring).
    """
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ConfigError(f"{where} = {text!r} is not an expression ({exc.msg}); write it in "
                          "Python's arithmetic syntax, such as 'u - k*(q - q_l)'") from None
    except (RecursionError, MemoryError, ValueError):
        raise ConfigError(f"{where} = {text!r} is nested too deeply or is not text; "
                          "write a plain arithmetic expression") from None
    reader = _Reader(text, where)
    try:
        reader.visit(tree.body)
    except RecursionError:
        raise ConfigError(f"{where} = {text!r} is nested too deeply; write a plain arithmetic "
                          "expression") from None
    return SideNames(names=tuple(sorted(reader.names)), derivatives=tuple(sorted(reader.derivatives)),
                     friction=tuple(sorted(reader.friction)))


class _Reader:
    """Walks one expression tree, refusing every node outside the grammar."""

    def __init__(self, text: str, where: str) -> None:
        self.text, self.where = text, where
        self.names: set[str] = set()
        self.derivatives: set[tuple[str, int]] = set()
        self.friction: set[str] = set()

    def refuse(self, what: str) -> ConfigError:
        return ConfigError(f"{self.where} = {self.text!r}: {what} is not allowed; an equation may use "
                           "numbers, names, + - * / **, and calls of diff, friction, "
                           + ", ".join(FUNCTIONS))

    def visit(self, node: ast.AST) -> None:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise self.refuse(f"the constant {node.value!r}")
            return
        if isinstance(node, ast.Name):
            if node.id in ("diff", "friction", *FUNCTIONS):
                raise self.refuse(f"the function name {node.id!r} without a call")
            self.names.add(node.id)
            return
        if isinstance(node, ast.BinOp):
            if type(node.op) not in _OPERATORS:
                raise self.refuse(_REFUSED.get(type(node.op), f"the operator {type(node.op).__name__}"))
            self.visit(node.left)
            self.visit(node.right)
            return
        if isinstance(node, ast.UnaryOp):
            if not isinstance(node.op, (ast.USub, ast.UAdd)):
                raise self.refuse(f"the operator {type(node.op).__name__}")
            self.visit(node.operand)
            return
        if isinstance(node, ast.Call):
            self.call(node)
            return
        if isinstance(node, ast.Attribute):
            raise self.refuse(f"attribute access '.{node.attr}'")
        if isinstance(node, ast.Compare):
            raise self.refuse("a comparison ('==', '<', ...; an equation has one '=')")
        raise self.refuse(f"a {type(node).__name__} expression")

    def call(self, node: ast.Call) -> None:
        if not isinstance(node.func, ast.Name):
            raise self.refuse("a call of anything but a bare function name")
        name = node.func.id
        if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
            raise self.refuse(f"keyword or starred arguments of {name}()")
        if name == "diff":
            self.diff(node)
        elif name == "friction":
            if len(node.args) != 1 or not isinstance(node.args[0], ast.Name):
                raise self.refuse("friction() of anything but one state name (friction(v))")
            self.friction.add(node.args[0].id)
            self.names.add(node.args[0].id)
        elif name in FUNCTIONS:
            if len(node.args) != 1:
                raise self.refuse(f"{name}() with {len(node.args)} arguments (it takes one)")
            self.visit(node.args[0])
        else:
            raise self.refuse(f"the function {name!r}")

    def diff(self, node: ast.Call) -> None:
        args = node.args
        if not 2 <= len(args) <= 3 or not isinstance(args[0], ast.Name):
            raise self.refuse("diff() of anything but a state name: diff(x, t) or diff(x, t, n)")
        if not (isinstance(args[1], ast.Name) and args[1].id == "t"):
            raise self.refuse("diff() with respect to anything but t")
        order = 1
        if len(args) == 3:
            n = args[2]
            if (not isinstance(n, ast.Constant) or isinstance(n.value, bool)
                    or not isinstance(n.value, int) or n.value < 1):
                raise self.refuse("diff(x, t, n) with n not a whole number >= 1")
            order = n.value
        self.derivatives.add((args[0].id, order))
        self.names.add(args[0].id)


# --------------------------------------------------------------------------- numeric evaluation
def _sign(x: float) -> float:
    """``sign(x)``: -1, 0 or 1 (SymPy's ``sign`` of a real number)."""
    return float((x > 0) - (x < 0))


#: The grammar's functions on real floats (:mod:`math`), by their names in :data:`FUNCTIONS`.
REAL_FUNCTIONS: dict[str, Callable[[Any], Any]] = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "sinh": math.sinh, "cosh": math.cosh,
    "tanh": math.tanh, "atan": math.atan, "exp": math.exp, "log": math.log, "sqrt": math.sqrt,
    "Abs": abs, "sign": _sign,
}


@dataclass(frozen=True)
class SideValues:
    """What a compiled side is evaluated at.

    ``values`` maps each free name (states, input, parameters) to a number; ``diff(x, n)``
    returns the value of ``diff(x, t, n)``; ``friction(v)`` the friction force at the
    state ``v``; ``functions`` the grammar's functions by name (:data:`REAL_FUNCTIONS`
    unless given, e.g. complex versions for a complex-step derivative).
    """

    values: Mapping[str, Any]
    diff: Callable[[str, int], Any]
    friction: Callable[[str], Any]
    functions: Mapping[str, Callable[[Any], Any]] = field(default_factory=lambda: REAL_FUNCTIONS)


def compile_side(text: str, where: str) -> Callable[[SideValues], Any]:
    """One side of an equation as a function of :class:`SideValues`, checked first.

    The text is read and checked by :func:`read_side` (the grammar); the checked tree
    is then compiled node by node into closures, so no text is ever run as Python.  A
    name missing from ``values`` is a :class:`ConfigError` naming it.

    Raises
    ------
    ConfigError
        The text is outside the grammar (as :func:`read_side`).

    Examples
    --------
    >>> f = compile_side("k*(q - q_l) + c*diff(q, t)", "plant.equations[2]")
    >>> f(SideValues({"k": 2.0, "q": 1.0, "q_l": 0.25, "c": 0.5}, diff=lambda x, n: 4.0,
    ...              friction=lambda v: 0.0))
    3.5
    >>> compile_side("__import__('os')", "plant.equations[0]")
    Traceback (most recent call last):
    ...
    symdesign.errors.ConfigError: plant.equations[0] = ...: the function '__import__' is not allowed; ...
    """
    read_side(text, where)                        # the grammar: never compile unchecked text
    body = ast.parse(text, mode="eval").body
    try:
        return _compile(body, text, where)
    except RecursionError:                        # pragma: no cover (read_side refuses first)
        raise ConfigError(f"{where} = {text!r} is nested too deeply; write a plain arithmetic "
                          "expression") from None


_ARITHMETIC: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b, ast.Pow: lambda a, b: a ** b,
}


def _compile(node: ast.AST, text: str, where: str) -> Callable[[SideValues], Any]:
    """The closure of one checked node (:class:`_Reader` has accepted the whole tree)."""
    if isinstance(node, ast.Constant):
        value = node.value
        return lambda env: value
    if isinstance(node, ast.Name):
        name = node.id

        def lookup(env: SideValues) -> Any:
            try:
                return env.values[name]
            except KeyError:
                raise ConfigError(f"{where} = {text!r}: the name {name!r} has no value; give it "
                                  "as a state, the input or a parameter") from None
        return lookup
    if isinstance(node, ast.UnaryOp):
        operand = _compile(node.operand, text, where)
        if isinstance(node.op, ast.USub):
            return lambda env: -operand(env)
        return operand
    if isinstance(node, ast.BinOp):
        left, right = _compile(node.left, text, where), _compile(node.right, text, where)
        op = _ARITHMETIC[type(node.op)]
        return lambda env: op(left(env), right(env))
    assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    name = node.func.id
    if name == "diff":
        x = node.args[0].id                                        # type: ignore[attr-defined]
        order = node.args[2].value if len(node.args) == 3 else 1   # type: ignore[attr-defined]
        return lambda env: env.diff(x, order)
    if name == "friction":
        v = node.args[0].id                                        # type: ignore[attr-defined]
        return lambda env: env.friction(v)
    arg = _compile(node.args[0], text, where)
    return lambda env: env.functions[name](arg(env))
