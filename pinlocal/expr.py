"""Safe parsing of the arithmetic strings allowed in model files (SPEC 4.1).

Only numbers, parameter names, ``+ - * /`` and parentheses are accepted.
The string is parsed with :mod:`ast` (which never executes anything) and
every node is checked against that whitelist; the result is a sympy
expression: ``Rational`` for integers and ``"p/q"`` strings, ``Float`` for
decimals, polynomials in the parameter symbols otherwise.
"""
from __future__ import annotations

import ast
from fractions import Fraction
from typing import Mapping

import sympy as sp

from .errors import ModelError
from .validate import MAX_MAGNITUDE

__all__ = ["parse_number", "is_exact", "MAX_EXPRESSION_LENGTH"]

MAX_EXPRESSION_LENGTH = 200


def _convert(node: ast.AST, symbols: Mapping[str, sp.Symbol], where: str) -> sp.Expr:
    if isinstance(node, ast.Expression):
        return _convert(node.body, symbols, where)
    if isinstance(node, ast.Constant) and type(node.value) in (int, float):
        if isinstance(node.value, int):
            return sp.Integer(node.value)
        if node.value != node.value or node.value in (float("inf"), float("-inf")):
            raise ModelError(f"{where}: not a finite number")
        return sp.Float(node.value)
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
            return sp.expand(a * b)
        if not b.is_number:
            raise ModelError(f"{where}: division by a parameter is not supported (screws must be polynomial in the parameters)")
        if b.is_zero:        # also a floating 0.0, which sympy >= 1.13 does not call equal to 0
            raise ModelError(f"{where}: division by zero")
        return sp.expand(a / b)
    raise ModelError(f"{where}: not an arithmetic expression of numbers and parameters")


def parse_number(value: object, symbols: Mapping[str, sp.Symbol], where: str) -> sp.Expr:
    """Parse one model number: int, float, or a safe arithmetic string.

    Parameters
    ----------
    value : int, float or str
        The raw TOML/YAML value.
    symbols : mapping of str to sympy.Symbol
        The parameters that may occur.
    where : str
        ``"file: field"`` prefix used in error messages.

    Examples
    --------
    >>> L = sp.Symbol("L")
    >>> parse_number("-3/2", {}, "m.toml: joint[1].point")
    -3/2
    >>> parse_number("2*L", {"L": L}, "m.toml: joint[1].point")
    2*L
    """
    if isinstance(value, bool):
        raise ModelError(f"{where}: expected a number, got a boolean")
    if isinstance(value, int):
        return _bounded(sp.Integer(value), where)
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise ModelError(f"{where}: not a finite number")
        return _bounded(sp.Float(value), where)
    if isinstance(value, Fraction):
        return _bounded(sp.Rational(value.numerator, value.denominator), where)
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


def _bounded(expr: sp.Expr, where: str) -> sp.Expr:
    """``expr`` unless one of its numbers exceeds :data:`pinlocal.validate.MAX_MAGNITUDE` in magnitude."""
    for a in ([expr] if expr.is_Number else expr.atoms(sp.Number)):
        if not a.is_finite or abs(a) > MAX_MAGNITUDE:
            shown = f"{float(a):g}" if abs(a) < 1e308 else "a number beyond 1e308"
            raise ModelError(f"{where}: {shown} is larger in magnitude than "
                             f"{MAX_MAGNITUDE:g} (rescale: answers do not depend on the unit of length)")
    return expr


def is_exact(expr: sp.Expr) -> bool:
    """True when the expression holds no floating-point number."""
    return not any(isinstance(a, sp.Float) for a in sp.preorder_traversal(expr))
