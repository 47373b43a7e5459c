"""Polynomial verbs of the local systems (minors, Schur complements, strata) on ``fmpq_mpoly`` / ``FPoly``.

One class for both coefficient kinds, optionally truncating products at a total degree ``K`` in
the first ``n`` generators (the joint or kernel variables; any further generators of an exact
context are symbolic parameters).  It replaces the first release's three adapters (``_Ops`` of
minors, ``_XOps`` / ``_UOps`` of strata); ``+ - *`` stay the elements' own operators.

Examples
--------
>>> import flint
>>> ctx = flint.fmpq_mpoly_ctx.get(("x1", "x2", "L"), "deglex")
>>> x1, x2, L = ctx.gens()
>>> ops = PolyOps(True, 2, ctx, nparams=1, K=2)
>>> str(ops.mul(x1 + L, x1 * x2 + x2))
'x1*x2*L + x1*x2 + x2*L'
>>> str(ops.without_constant(x1 + L)), ops.constant_value(x1 + L)
('x1', None)
>>> f = PolyOps(False, 2, K=1)
>>> from pinlocal.rings.floating import FPoly
>>> f.is_zero(f.mul(FPoly.variable(2, 0), FPoly.variable(2, 1)))
True
"""
from __future__ import annotations

from typing import Any, Sequence

import flint
import numpy as np

from .floating import FPoly

__all__ = ["PolyOps", "xdegree"]


def xdegree(p: Any, n: int) -> int:
    """Total degree of an ``fmpq_mpoly`` in its first ``n`` generators."""
    degs = p.degrees()
    if not any(degs[n:]):
        return p.total_degree()
    return max(sum(m[:n]) for m in p.monoms())


class PolyOps:
    """The verbs of :class:`~pinlocal.rings.protocol.PolynomialRing` for one kind of polynomial.

    Parameters
    ----------
    exact : bool
        ``fmpq_mpoly`` elements (else :class:`FPoly` in ``n`` variables).
    n : int
        Number of leading generators that count for degrees (joint or kernel variables).
    ctx : fmpq_mpoly_ctx, optional
        Exact context (then ``zero()`` is its zero; without it the integer 0, which the exact
        verbs accept as an element).
    nparams : int
        Trailing parameter generators of ``ctx``.
    K : int, optional
        :meth:`mul` truncates products at total degree ``K`` (``None``: exact products).
    """

    def __init__(self, exact: bool, n: int, ctx: Any = None, nparams: int = 0, K: int | None = None):
        self.exact = exact
        self.n = n
        self.ctx = ctx
        self.nparams = nparams
        self.K = K
        self._zero = (ctx.constant(0) if ctx is not None else 0) if exact else FPoly(n)

    def truncated(self, K: int) -> "PolyOps":
        """The same verbs with products truncated at degree ``K``."""
        return PolyOps(self.exact, self.n, self.ctx, self.nparams, K)

    def zero(self) -> Any:
        return self._zero

    def is_zero(self, p: Any, atol: float = 0.0) -> bool:
        """Exact: ``p == 0``; floats: every coefficient ``<= atol`` in absolute value."""
        if isinstance(p, int):
            return p == 0
        if self.exact:
            return p.is_zero()
        return p.max_abs() <= atol

    def scale(self, p: Any, c: Any) -> Any:
        return p * c if self.exact else p * float(c)

    def mul(self, a: Any, b: Any) -> Any:
        """``a * b``, truncated at degree ``K`` when set."""
        p = a * b
        return p if self.K is None else self.truncate(p, self.K)

    def constant_value(self, p: Any) -> Any:
        """The number ``p`` is (fmpq or float), or ``None`` when it involves parameters."""
        if self.exact:
            if isinstance(p, int):
                return flint.fmpq(p)
            if p.is_zero():
                return flint.fmpq(0)
            if not p.is_constant():
                return None
            return p.leading_coefficient()
        return float(p.homogeneous(0)[0]) if 0 in p.c else 0.0

    def _from_terms(self, p: Any, terms: dict) -> Any:
        if terms:
            return (self.ctx or p.context()).from_dict(terms)
        return self._zero

    def without_constant(self, p: Any) -> Any:
        """``p`` minus its part of degree 0 in the first ``n`` variables."""
        if self.exact:
            if isinstance(p, int):
                return 0
            n = self.n
            return self._from_terms(p, {m: c for m, c in p.to_dict().items() if sum(m[:n]) > 0})
        return FPoly(p.m, {d: v for d, v in p.c.items() if d > 0})

    def degree_part(self, p: Any, d: int) -> Any:
        """Homogeneous part of degree ``d`` in the first ``n`` variables."""
        if self.exact:
            n = self.n
            return self._from_terms(p, {m: c for m, c in p.to_dict().items() if sum(m[:n]) == d})
        v = p.c.get(d)
        return FPoly(self.n, {d: v}) if v is not None else FPoly(self.n)

    def truncate(self, p: Any, d: int) -> Any:
        """Drop the terms of degree above ``d`` in the first ``n`` variables."""
        if isinstance(p, int):
            return p
        if self.exact:
            n = self.n
            if p.is_zero() or xdegree(p, n) <= d:
                return p
            return self._from_terms(p, {m: c for m, c in p.to_dict().items() if sum(m[:n]) <= d})
        return p.truncate(d)

    def evaluate(self, p: Any, x: Sequence[float]) -> float:
        """Value at a float point ``x`` (``n`` values, then the parameter values in exact mode)."""
        x = np.asarray(x, dtype=float)
        if self.exact:
            return float(sum(float(c) * float(np.prod(x[:len(m)] ** np.asarray(m, dtype=float)))
                             for m, c in p.terms()))
        return float(p(x[:self.n]))

    def max_abs(self, p: Any) -> float:
        if self.exact:
            return max((abs(float(c)) for _, c in p.terms()), default=0.0)
        return p.max_abs()
