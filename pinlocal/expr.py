"""Model numbers: safe parsing of the arithmetic strings allowed in model files (README: TOML screw model), and their kinds.

Only numbers, parameter names, ``+ - * /`` and parentheses are accepted.
The string is parsed with :mod:`ast` (which never executes anything) and
every node is checked against that whitelist.  The result is a *model number*:

* :class:`fractions.Fraction` for integers and ``"p/q"`` strings (exact),
* ``float`` for decimals (floating),
* a sympy expression (a polynomial in the parameter symbols) only when a parameter occurs.

So an exact or floating model never needs sympy (it is imported only for symbolic entries;
sympy numbers produced elsewhere, e.g. by parameter substitution, are accepted everywhere).
:func:`is_exact`, :func:`is_symbolic`, :func:`is_zero`, :func:`expand` and :func:`free_symbols`
classify model numbers of any of these kinds.
"""
from __future__ import annotations

import ast
import math
from fractions import Fraction
from typing import Any, Mapping

from .errors import ModelError
from .validate import MAX_MAGNITUDE

__all__ = ["parse_number", "is_exact", "is_symbolic", "is_zero", "expand", "free_symbols", "as_number",
           "MAX_EXPRESSION_LENGTH"]

MAX_EXPRESSION_LENGTH = 200


def is_symbolic(v: Any) -> bool:
    """True for a sympy object (a model with parameters; sympy numbers from substitution)."""
    return type(v).__module__.split(".", 1)[0] == "sympy"


def expand(v: Any) -> Any:
    """``sympy.expand`` for symbolic entries; numbers unchanged."""
    if is_symbolic(v):
        import sympy as sp
        return sp.expand(v)
    return v


def free_symbols(v: Any) -> set:
    """The parameter symbols in a model number (empty for numbers)."""
    return set(v.free_symbols) if is_symbolic(v) else set()


def is_zero(v: Any) -> bool:
    """Whether a model number is zero (a floating ``0.0`` is; sympy >= 1.13 does not call it equal to 0)."""
    if is_symbolic(v):
        import sympy as sp
        return bool(sp.expand(v).is_zero)
    return v == 0


def as_number(v: Any) -> Any:
    """A model number ready for arithmetic: a Python ``int`` as ``Fraction`` (quotients stay exact)."""
    return Fraction(v) if isinstance(v, int) and not isinstance(v, bool) else v


def _convert(node: ast.AST, symbols: Mapping[str, Any], where: str) -> Any:
    if isinstance(node, ast.Expression):
        return _convert(node.body, symbols, where)
    if isinstance(node, ast.Constant) and type(node.value) in (int, float):
        if isinstance(node.value, int):
            return Fraction(node.value)
        if not math.isfinite(node.value):
            raise ModelError(f"{where}: not a finite number")
        return node.value
    if isinstance(node, ast.Name):
        if node.id not in symbols:
            raise ModelError(f"{where}: unknown parameter '{node.id}'")
        return symbols[node.id]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        v = _convert(node.operand, symbols, where)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div)):
        a = _convert(node.left, symbols, where)
        b = _convert(node.right, symbols, where)
        if isinstance(node.op, ast.Add):
            return a + b
        if isinstance(node.op, ast.Sub):
            return a - b
        if isinstance(node.op, ast.Mult):
            return expand(a * b)
        if free_symbols(b):
            raise ModelError(f"{where}: division by a parameter is not supported (screws must be polynomial in the parameters)")
        if is_zero(b):
            raise ModelError(f"{where}: division by zero")
        return expand(a / b)
    raise ModelError(f"{where}: not an arithmetic expression of numbers and parameters")


def parse_number(value: object, symbols: Mapping[str, Any], where: str) -> Any:
    """Parse one model number: int, float, or a safe arithmetic string (module docstring).

    Parameters
    ----------
    value : int, float, Fraction or str
        The raw TOML/YAML value.
    symbols : mapping of str to sympy.Symbol
        The parameters that may occur.
    where : str
        ``"file: field"`` prefix used in error messages.

    Returns
    -------
    Fraction, float, or a sympy expression (only when a parameter occurs).

    Examples
    --------
    >>> parse_number("-3/2", {}, "m.toml: joint[1].point")
    Fraction(-3, 2)
    >>> parse_number("0.25 * 2", {}, "m.toml: joint[1].point")
    0.5
    >>> import sympy as sp
    >>> L = sp.Symbol("L")
    >>> parse_number("2*L", {"L": L}, "m.toml: joint[1].point")
    2*L
    """
    if isinstance(value, bool):
        raise ModelError(f"{where}: expected a number, got a boolean")
    if isinstance(value, int):
        return _bounded(Fraction(value), where)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ModelError(f"{where}: not a finite number")
        return _bounded(value, where)
    if isinstance(value, Fraction):
        return _bounded(value, where)
    if isinstance(value, str):
        text = value.strip()
        if not text or len(text) > MAX_EXPRESSION_LENGTH:
            raise ModelError(f"{where}: empty or overlong expression")
        try:
            tree = ast.parse(text, mode="eval")
        except SyntaxError:
            raise ModelError(f"{where}: cannot parse '{text}' as arithmetic") from None
        return _bounded(_convert(tree, symbols, where), where)
    raise ModelError(f"{where}: expected a number or an arithmetic string, got {type(value).__name__}")


def _bounded(expr: Any, where: str) -> Any:
    """``expr`` unless one of its numbers exceeds :data:`pinlocal.validate.MAX_MAGNITUDE` in magnitude."""
    if is_symbolic(expr):
        import sympy as sp
        nums = [expr] if expr.is_Number else list(expr.atoms(sp.Number))
    else:
        nums = [expr]
    for a in nums:
        finite = a.is_finite if is_symbolic(a) else math.isfinite(a)
        if not finite or abs(a) > MAX_MAGNITUDE:
            shown = f"{float(a):g}" if finite and abs(a) < 1e308 else "a number beyond 1e308"
            raise ModelError(f"{where}: {shown} is larger in magnitude than "
                             f"{MAX_MAGNITUDE:g} (rescale: answers do not depend on the unit of length)")
    return expr


def is_exact(expr: Any) -> bool:
    """True when the model number holds no floating-point number.

    >>> is_exact(Fraction(1, 2)), is_exact(0.5), is_exact(3)
    (True, False, True)
    """
    if is_symbolic(expr):
        import sympy as sp
        return not any(isinstance(a, sp.Float) for a in sp.preorder_traversal(expr))
    return not isinstance(expr, float) and not (hasattr(expr, "dtype") and expr.dtype.kind == "f")
