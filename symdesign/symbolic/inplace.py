"""The printed evaluator's arithmetic reusing its own temporaries.

``a*b*c`` in numpy allocates one array for ``a*b`` and another for its product with
``c``; on blocks of thousands of rows the fresh arrays cost about as much as the
arithmetic (a new output is not in the cache).  :func:`rewrite` turns every ``+``,
``-``, ``*``, ``/`` and unary ``-`` of the printed source whose operand is the result of
another operation (a temporary no name holds) into a call that writes into that
temporary (``numpy.multiply(t, c, out=t)``).  The calls fall back to the plain operator
unless the temporary is a float array of at least one dimension and the other operand
a number or a float array of its shape, so the values and types are those of the plain
source bit for bit: an element-wise IEEE operation rounds the same whether its output
is new or an input.  Powers are left as printed.

Before that, :func:`share` computes once what the printed source computes several times:
an arithmetic subexpression (operators on names and constants only) that occurs more
than once in a function of assignments is assigned to a new name before its first use.
The same operations on the same operands in the same order give the same numbers, and
the expanded deadbeat polynomials repeat many products (``Dp_1*Dp_2*Np_1`` heads several
terms): about a fifth of the position loop's ``outer()`` operations.

Examples
--------
>>> import numpy as np
>>> ns = {}
>>> exec(compile(rewrite("def f(a, b):\\n    return -(a*b*2.0 - a)/b\\n"), "<f>", "exec"),
...      {**HELPERS}, ns)
>>> a, b = np.array([1.0, 2.0]), np.array([3.0, 5.0])
>>> bool(np.array_equal(ns["f"](a, b), -(a*b*2.0 - a)/b)), ns["f"](1.0, 3.0) == -(1.0*3.0*2.0 - 1.0)/3.0
(True, True)
"""

from __future__ import annotations

import ast
from typing import Any

import numpy as np

_F8 = np.dtype(float)
_NUMBER = (float, int, np.float64)


def _fits(t: Any, other: Any) -> bool:
    """Whether ``t`` (a temporary) can take the result of ``t`` with ``other``."""
    if type(t) is not np.ndarray or t.dtype != _F8 or not t.ndim:
        return False
    if type(other) in _NUMBER:
        return True
    return type(other) is np.ndarray and other.dtype == _F8 and (other.shape == t.shape or not other.ndim)


def _lmul(t, r):
    return np.multiply(t, r, out=t) if _fits(t, r) else t * r


def _rmul(a, t):
    return np.multiply(a, t, out=t) if _fits(t, a) else a * t


def _ladd(t, r):
    return np.add(t, r, out=t) if _fits(t, r) else t + r


def _radd(a, t):
    return np.add(a, t, out=t) if _fits(t, a) else a + t


def _lsub(t, r):
    return np.subtract(t, r, out=t) if _fits(t, r) else t - r


def _rsub(a, t):
    return np.subtract(a, t, out=t) if _fits(t, a) else a - t


def _ldiv(t, r):
    return np.true_divide(t, r, out=t) if _fits(t, r) else t / r


def _rdiv(a, t):
    return np.true_divide(a, t, out=t) if _fits(t, a) else a / t


def _neg(t):
    return np.negative(t, out=t) if _fits(t, 0.0) else -t


#: The names :func:`rewrite`'s output calls, to put in the namespace it runs in.
HELPERS = {"_ip_lmul": _lmul, "_ip_rmul": _rmul, "_ip_ladd": _ladd, "_ip_radd": _radd,
           "_ip_lsub": _lsub, "_ip_rsub": _rsub, "_ip_ldiv": _ldiv, "_ip_rdiv": _rdiv,
           "_ip_neg": _neg}
_OPS = {ast.Mult: "mul", ast.Add: "add", ast.Sub: "sub", ast.Div: "div"}


def _owned(node: ast.AST) -> bool:
    """Whether ``node`` evaluates to a new object no name holds (an operation's result)."""
    return isinstance(node, (ast.BinOp, ast.UnaryOp)) or (
        isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in HELPERS)


class _Rewriter(ast.NodeTransformer):
    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        op = _OPS.get(type(node.op))
        if op is None:
            return node
        side = "l" if _owned(node.left) else "r" if _owned(node.right) else None
        if side is None:
            return node
        return ast.copy_location(ast.Call(ast.Name(f"_ip_{side}{op}", ast.Load()),
                                          [node.left, node.right], []), node)

    def visit_UnaryOp(self, node: ast.UnaryOp) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.op, ast.USub) and _owned(node.operand):
            return ast.copy_location(ast.Call(ast.Name("_ip_neg", ast.Load()), [node.operand], []), node)
        return node


def rewrite(source: str) -> str:
    """``source`` with its repeated subexpressions shared (:func:`share`) and its
    operations on temporaries done in place (see the module).

    Examples
    --------
    >>> rewrite("x = a*b*c - d")
    'x = _ip_lsub(_ip_lmul(a * b, c), d)'
    """
    tree = ast.fix_missing_locations(_Rewriter().visit(ast.parse(share(source))))
    return ast.unparse(tree)


#: Node types whose presence makes :func:`share` leave a function alone (evaluation
#: that is conditional, deferred or repeated).
_LAZY = (ast.IfExp, ast.BoolOp, ast.Lambda, ast.ListComp, ast.SetComp, ast.DictComp,
         ast.GeneratorExp, ast.NamedExpr, ast.Await, ast.Yield, ast.YieldFrom)
_SHARED = "_ip_s"


def _keys(root: ast.AST) -> dict[int, tuple]:
    """A structural key for every node under ``root`` that is an arithmetic subexpression
    on at least one name (operators on names and constants only), by ``id``."""
    keys: dict[int, tuple] = {}

    def visit(node: ast.AST) -> tuple | None:
        """The node's key, or None if it is not made of names, constants and operators;
        the key's second element says whether a name occurs in it."""
        children = [visit(c) for c in ast.iter_child_nodes(node)]
        if isinstance(node, ast.Name):
            return ("N", node.id), True
        if isinstance(node, ast.Constant):
            return ("C", type(node.value).__name__, repr(node.value)), False
        if isinstance(node, ast.Attribute):
            base = visit(node.value)
            return None if base is None else (("A", base[0], node.attr), base[1])
        if isinstance(node, (ast.BinOp, ast.UnaryOp)):
            parts = [c for c in children if c is not None and c[0] != ("op",)]
            if any(c is None for c in children) or len(parts) != (2 if isinstance(node, ast.BinOp) else 1):
                return None
            key = (type(node.op).__name__, *(c[0] for c in parts))
            named = any(c[1] for c in parts)
            if named:
                keys[id(node)] = key
            return key, named
        if isinstance(node, (ast.operator, ast.unaryop, ast.expr_context)):
            return ("op",), False
        return None

    visit(root)
    return keys


def _straight(fn: ast.FunctionDef) -> bool:
    """Whether ``fn`` is assignments to distinct names that are not its arguments, then
    returns: what :func:`share` can insert assignments into."""
    args = {a.arg for a in fn.args.args + fn.args.kwonlyargs + fn.args.posonlyargs}
    seen: set[str] = set()
    for st in fn.body:
        if isinstance(st, ast.Assign):
            if len(st.targets) != 1 or not isinstance(st.targets[0], ast.Name):
                return False
            name = st.targets[0].id
            if name in seen or name in args:
                return False
            seen.add(name)
        elif not isinstance(st, ast.Return):
            return False
    return not any(isinstance(n, _LAZY) for n in ast.walk(fn))


class _Replace(ast.NodeTransformer):
    """Replaces each node whose id is in ``targets`` by the name it maps to."""

    def __init__(self, targets: dict[int, str]):
        self.targets = targets

    def visit(self, node: ast.AST) -> ast.AST:
        name = self.targets.get(id(node))
        if name is not None:
            return ast.copy_location(ast.Name(name, ast.Load()), node)
        return super().visit(node)


def _outermost(node: ast.AST, at: int, keys: dict[int, tuple], times: dict[tuple, int],
               groups: dict[tuple, list]) -> None:
    """Collect into ``groups`` the outermost nodes under ``node`` (in statement ``at``)
    whose key occurs more than once."""
    k = keys.get(id(node))
    if k is not None and times[k] > 1:
        groups.setdefault(k, []).append((at, node))
        return
    for child in ast.iter_child_nodes(node):
        _outermost(child, at, keys, times, groups)


def _share_function(fn: ast.FunctionDef, taken: set[str]) -> None:
    count = 0
    while True:
        keys = _keys(fn)
        times: dict[tuple, int] = {}
        for k in keys.values():
            times[k] = times.get(k, 0) + 1
        # The outermost occurrences of repeated subexpressions, statement by statement.
        groups: dict[tuple, list[tuple[int, ast.AST]]] = {}
        for i, st in enumerate(fn.body):
            _outermost(st, i, keys, times, groups)
        groups = {k: g for k, g in groups.items() if len(g) > 1}
        if not groups:
            return
        definitions: dict[int, list[ast.stmt]] = {}
        targets: dict[int, str] = {}
        for g in groups.values():
            while f"{_SHARED}{count}" in taken:
                count += 1
            name = f"{_SHARED}{count}"
            taken.add(name)
            definitions.setdefault(g[0][0], []).append(
                ast.Assign([ast.Name(name, ast.Store())], g[0][1], lineno=0))
            targets.update((id(node), name) for _, node in g)
        replace = _Replace(targets)
        body: list[ast.stmt] = []
        for i, st in enumerate(fn.body):
            for d in definitions.get(i, []):
                body.append(d)
            body.append(replace.visit(st))
        fn.body = body


def share(source: str) -> str:
    """``source`` with each arithmetic subexpression that a function of assignments
    computes more than once computed once, into a new name (``_ip_s0``, ...), just before
    the first statement that uses it.

    Only operators on names and constants are shared (no calls), and only in functions
    whose bodies are assignments to distinct names and returns, with nothing evaluated
    conditionally: there, the value of such a subexpression is the same wherever it
    occurs, and computing it earlier changes nothing but when.

    Examples
    --------
    >>> print(share("def f(a, b, c):\\n    x = a*b*c\\n    return x + a*b"))
    def f(a, b, c):
        _ip_s0 = a * b
        x = _ip_s0 * c
        return x + _ip_s0
    """
    tree = ast.parse(source)
    taken = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    for fn in tree.body:
        if isinstance(fn, ast.FunctionDef) and _straight(fn):
            _share_function(fn, taken)
    return ast.unparse(ast.fix_missing_locations(tree))
