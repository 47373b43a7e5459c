"""Exact decision: do homogeneous rational forms have a common non-zero REAL zero? (Groebner bases over Q).

Used for exact models in ``d >= 3`` kernel coordinates instead of the numerical sphere search:
if the lowest-order forms ``G_j`` have no common real zero other than 0, the germ is an isolated
point (``max_j |g_j| / |u|^m_j`` is bounded below near 0).

Procedure (sound; ``None`` when it cannot decide):

1. the Groebner basis (grevlex) of ``(G_1, ..., G_m)`` over ``Q``: a zero-dimensional ideal of
   homogeneous forms has the origin as its only complex zero -> no real one (``True``);
2. otherwise the projective zero set is split into the charts ``u_1 = ... = u_(i-1) = 0, u_i = 1``
   (the first non-zero coordinate); in each chart the lex Groebner basis either is ``{1}`` (no
   point) or, when the chart's ideal is zero-dimensional, contains a univariate eliminant in each
   variable whose real roots contain the projections of all real points: an eliminant without
   real roots -> no real point in that chart (Sturm count).  A chart where every eliminant has a
   real root, or of positive dimension: ``None``.
"""
from __future__ import annotations

from typing import Sequence

__all__ = ["no_common_real_zero", "exact_isolated"]


def _expr(form: dict, xs) -> object:
    import sympy as sp
    out = 0
    for m, c in form.items():
        t = sp.Rational(int(c.p), int(c.q))
        for x, k in zip(xs, m):
            if k:
                t = t * x ** k
        out += t
    return out


def no_common_real_zero(forms: Sequence[dict], d: int) -> bool | None:
    """``True`` when the exact homogeneous ``forms`` (``{exponents: fmpq}``) have no common real zero but 0.

    ``None``: not decided by this procedure (module docstring).

    Examples
    --------
    >>> import flint
    >>> q = lambda **t: {tuple(int(c) for c in k[1:]): flint.fmpq(v) for k, v in t.items()}
    >>> no_common_real_zero([q(e200=1, e020=1, e002=-1), q(e110=1), q(e101=1, e011=1)], 3)
    True
    """
    import sympy as sp
    xs = sp.symbols(f"u1:{d + 1}")
    polys = [sp.expand(_expr(f, xs)) for f in forms]
    polys = [p for p in polys if p != 0]
    if not polys:
        return False
    G = sp.groebner(polys, *xs, order="grevlex")
    if G.exprs == [1] or G.is_zero_dimensional:
        return True
    for i in range(d):
        sub = {xs[k]: 0 for k in range(i)}
        sub[xs[i]] = 1
        rest = xs[i + 1:]
        chart = [sp.expand(p.subs(sub)) for p in polys]
        chart = [p for p in chart if p != 0]
        if any(p.is_number for p in chart):
            continue                                   # a non-zero constant: no point with this pattern
        if not chart:
            return False                               # every form vanishes on the whole chart: real zeros
        if not _chart_has_no_real_point(chart, rest):
            return None
    return True


def _chart_has_no_real_point(chart: list, rest: Sequence) -> bool:
    """Zero-dimensional chart ideal whose eliminant in some variable has no real root (module docstring)."""
    import sympy as sp
    for v in reversed(rest):
        order = [x for x in rest if x != v] + [v]
        Gc = sp.groebner(chart, *order, order="lex")
        if Gc.exprs == [1]:
            return True
        if not Gc.is_zero_dimensional:
            return False
        last = [p for p in Gc.exprs if p.free_symbols <= {v}]
        if last and sp.Poly(last[0], v).count_roots() == 0:
            return True
    return False


def exact_isolated(eqs: Sequence[dict], d: int, order: int, m_min: int):
    """An isolated-point :class:`Germ` certified exactly from the lowest forms, or ``None`` (module docstring).

    Level ``i``: the lowest forms of the equations of lowest degree ``<= i``; the first level whose
    forms have no common non-zero real zero gives ``K^i = {0}`` (as in :mod:`.germ_numeric`).
    """
    from .germ_types import Germ
    forms = []
    for e in eqs:
        mj = min(sum(mm) for mm in e)
        forms.append((mj, {mm: c for mm, c in e.items() if sum(mm) == mj}))
    for i in sorted({mj for mj, _ in forms}):
        if no_common_real_zero([f for mj, f in forms if mj <= i], d) is True:
            seq = [(k, d) for k in range(1, m_min)] + [(k, None) for k in range(m_min, i)] + [(i, 0)]
            return Germ(0, [], "isolated", order, m_min, [], i, 0, d, sequence=seq)
    return None
