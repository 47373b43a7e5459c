"""Exact ring: python-flint ``fmpq_mpoly`` in the joint variables followed by the symbolic parameters.

Conversions of model numbers (screw entries of a :class:`~pinlocal.mechanism.Mechanism`:
``Fraction``, or sympy expressions when the model has parameters, :mod:`pinlocal.expr`) and of
single rationals (:func:`to_fmpq`).  sympy is imported only for symbolic entries.
"""
from __future__ import annotations

from fractions import Fraction
from functools import lru_cache
from typing import Any, Sequence

import flint

from ..expr import is_symbolic

__all__ = ["ExactRing", "sympy_to_fmpq_mpoly", "fmpq_mpoly_to_sympy", "to_fmpq"]


def to_fmpq(v: Any) -> flint.fmpq:
    """An exact rational (int, Fraction, fmpq, sympy Rational, rational string) as ``fmpq``.

    >>> to_fmpq(Fraction(-3, 2)), to_fmpq("1/4"), to_fmpq(2)
    (-3/2, 1/4, 2)
    """
    if isinstance(v, flint.fmpq):
        return v
    if isinstance(v, int):
        return flint.fmpq(v)
    if isinstance(v, Fraction):
        return flint.fmpq(v.numerator, v.denominator)
    if isinstance(v, str):
        try:
            f = Fraction(v.strip())
        except ValueError:
            return _sympy_to_fmpq(v)
        return flint.fmpq(f.numerator, f.denominator)
    if isinstance(v, float):
        f = Fraction(v)                  # the binary value, exactly (as sympy.Rational(float) does)
        return flint.fmpq(f.numerator, f.denominator)
    return _sympy_to_fmpq(v)


@lru_cache(maxsize=4096)
def _sympy_to_fmpq(v: Any) -> flint.fmpq:
    import sympy as sp
    r = sp.Rational(sp.nsimplify(v) if isinstance(v, str) else v)
    return flint.fmpq(int(r.p), int(r.q))


def sympy_to_fmpq_mpoly(expr: Any, ctx: flint.fmpq_mpoly_ctx, symbols: Sequence[Any],
                        offset: int) -> flint.fmpq_mpoly:
    """Convert a polynomial in ``symbols`` with rational coefficients to ``fmpq_mpoly``.

    ``symbols[i]`` becomes generator ``offset + i`` of ``ctx``; a plain rational (no sympy) is a constant.
    """
    if not is_symbolic(expr):
        return ctx.constant(to_fmpq(expr))
    import sympy as sp
    expr = sp.expand(sp.sympify(expr))
    if not expr.free_symbols:
        r = sp.Rational(expr)
        return ctx.constant(flint.fmpq(int(r.p), int(r.q)))
    poly = sp.Poly(expr, *symbols)
    nv = ctx.nvars()
    out = {}
    for mon, coeff in poly.terms():
        e = [0] * nv
        for i, m in enumerate(mon):
            e[offset + i] = int(m)
        r = sp.Rational(coeff)
        out[tuple(e)] = flint.fmpq(int(r.p), int(r.q))
    return ctx.from_dict(out)


def fmpq_mpoly_to_sympy(p: flint.fmpq_mpoly, gens: Sequence[Any]) -> Any:
    """Convert ``fmpq_mpoly`` to a sympy expression in ``gens`` (display only)."""
    import sympy as sp
    out = sp.Integer(0)
    for mon, c in p.terms():
        t = sp.Rational(int(c.p), int(c.q))
        for g, e in zip(gens, mon):
            if e:
                t *= g ** int(e)
        out += t
    return out


class ExactRing:
    """Exact rational polynomials in ``x_1..x_n`` followed by the parameters."""

    exact = True

    def __init__(self, n: int, parameters: Sequence[str] = ()):
        self.n = n
        self.parameters = tuple(parameters)
        names = tuple(f"x{i + 1}" for i in range(n)) + self.parameters
        self.ctx = flint.fmpq_mpoly_ctx.get(names, "deglex")
        self._gens = self.ctx.gens()
        if self.parameters:               # symbolic parameters: the only exact models that need sympy
            import sympy as sp
            self._symbols = [sp.Symbol(p) for p in self.parameters]
        else:
            self._symbols = []
        self._zero = self.ctx.constant(0)

    def constant(self, value: Any, joints: Sequence[int] = ()) -> flint.fmpq_mpoly:
        return sympy_to_fmpq_mpoly(value, self.ctx, self._symbols, self.n)

    def zero(self, joints: Sequence[int] = ()) -> flint.fmpq_mpoly:
        return self._zero

    def variables(self, joints: Sequence[int]) -> list:
        return [self._gens[j] for j in joints]

    def scale(self, c: Any, factor: Any) -> Any:
        if is_symbolic(factor) or isinstance(factor, Fraction):
            factor = to_fmpq(factor)
        return c * factor

    def terms(self, c: flint.fmpq_mpoly, joints: Sequence[int] | None = None) -> list[tuple[tuple[int, ...], Any]]:
        """``[(exponents, fmpq)]``, exponents over the joint variables then the parameters."""
        if isinstance(c, (int, float)):
            return [] if c == 0 else [((0,) * self.ctx.nvars(), flint.fmpq(c))]
        return [(tuple(int(e) for e in m), q) for m, q in c.terms()]

    def sympy(self, c: Any) -> Any:
        import sympy as sp
        gens = [sp.Symbol(f"x{i + 1}") for i in range(self.n)] + self._symbols
        if isinstance(c, int):
            return sp.Integer(c)
        return fmpq_mpoly_to_sympy(c, gens)
