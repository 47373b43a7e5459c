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

:func:`real_projective_zeros` finds the real common zeros themselves (the tangent directions of the
curves of ``V``, :func:`pinlocal.local.germ_numeric.curves_through`) when they are finitely many and
simple, chart by chart: the lex Groebner basis (grevlex basis, then FGLM) of a zero-dimensional radical
chart ideal in *shape position*, ``{x_1 - p_1(v), ..., x_k - p_k(v), e(v)}`` with ``e`` squarefree (one order of the
variables per choice of ``v``), is a rational univariate representation: the real points are
``(p_1(r), ..., p_k(r), r)`` for the real roots ``r`` of ``e`` (isolated exactly, refined to 30 digits),
all simple, so the lowest forms' Jacobian has full rank there (non-degenerate tangent directions).
The search is complete, unlike the numerical multi-start of :mod:`.germ_numeric`.

Cost: for ``m`` forms of degree ``<= p`` in ``d`` variables with finitely many projective zeros, the
number of complex zeros is at most ``p^(d-1)`` (Bezout); a lex basis of a zero-dimensional ideal with
``D`` solutions costs ``O(d D^3)`` field operations after a degree-ordered basis (FGLM), itself
``p^O(d)``, and the real roots of the eliminant of degree ``D`` are isolated in time polynomial in ``D``
and its bit size: single exponential in ``d`` (a positive-dimensional zero set is not handled here).
"""
from __future__ import annotations

from typing import Sequence

__all__ = ["no_common_real_zero", "exact_isolated", "real_projective_zeros", "bezout", "MAX_BEZOUT"]

# cost cap of the chart eliminations: the Bezout number bounds the number of complex zeros D; beyond
# 32 (about 5 s for d = 6 quadrics, growing like D^3, docs/benchmarks.md) the callers fall back to the
# numerical search of germ_numeric, as for floating models
MAX_BEZOUT = 32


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

    ``None``: not decided by this procedure (module docstring), or the chart eliminations would cost too
    much (:func:`bezout` above :data:`MAX_BEZOUT`).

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
    if bezout(forms, d) > MAX_BEZOUT:
        return None                                    # the chart eliminations would be too costly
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


def bezout(forms: Sequence[dict], d: int) -> int:
    """Product of the ``d - 1`` largest degrees: a bound on the number of projective zeros when finite."""
    degs = sorted((min(sum(m) for m in f) for f in forms if f), reverse=True)[:d - 1]
    out = 1
    for k in degs:
        out *= k
    return out


def _chart_has_no_real_point(chart: list, rest: Sequence) -> bool:
    """Zero-dimensional chart ideal whose eliminant in some variable has no real root (module docstring)."""
    import sympy as sp
    for v in reversed(rest):
        order = [x for x in rest if x != v] + [v]
        Gd = sp.groebner(chart, *order, order="grevlex")
        if Gd.exprs == [1]:
            return True
        if not Gd.is_zero_dimensional:
            return False
        Gc = Gd.fglm("lex")                # lex directly is far slower (minutes for d = 4 cubics)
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
            return Germ.isolated(d, order, min_order=m_min, cone_order=i, sequence=seq)
    return None


def _shape_points(chart: list, rest: Sequence) -> list | None:
    """Real points of a zero-dimensional chart ideal from a shape-position lex basis (module docstring), or
    ``None`` when no variable order gives one (not radical, or not in shape position)."""
    import sympy as sp
    for v in reversed(rest):
        order = [x for x in rest if x != v] + [v]
        Gd = sp.groebner(chart, *order, order="grevlex")
        if Gd.exprs == [1]:
            return []
        if not Gd.is_zero_dimensional:
            return None
        Gc = Gd.fglm("lex")                        # degree order first, then FGLM: far cheaper than lex directly
        if len(Gc.exprs) != len(rest):
            continue
        *lin, e = Gc.exprs
        if e.free_symbols - {v}:
            continue
        param = {}
        for x, p in zip(order[:-1], lin):
            P = sp.Poly(p, x)
            if P.degree() != 1 or not P.LC().is_number or (p.free_symbols - {x, v}):
                break
            param[x] = sp.expand(x - p / P.LC())
        else:
            E = sp.Poly(e, v)
            if sp.degree(sp.gcd(E, E.diff(v))) > 0:
                continue                            # a multiple root: a degenerate zero
            pts = []
            for r in E.real_roots():
                rv = sp.N(r, 30)
                pts.append([sp.N(param[x].subs(v, rv), 30) if x in param else rv for x in rest])
            return pts
    return None


def real_projective_zeros(forms: Sequence[dict], d: int) -> list | None:
    """Every real common zero but 0 of exact homogeneous ``forms``, one unit vector (floats, shape ``(d,)``)
    per line, when they are finitely many and simple (module docstring); ``None`` otherwise.

    Examples
    --------
    >>> import flint
    >>> q = lambda **t: {tuple(int(c) for c in k[1:]): flint.fmpq(v) for k, v in t.items()}
    >>> zs = real_projective_zeros([q(e110=1, e002=-1), q(e101=1, e020=-1)], 3)    # xy = z^2, xz = y^2
    >>> sorted(tuple(round(float(c), 6) for c in z) for z in zs)
    [(0.57735, 0.57735, 0.57735), (1.0, 0.0, 0.0)]
    """
    import numpy as np
    import sympy as sp
    xs = sp.symbols(f"u1:{d + 1}")
    polys = [p for p in (sp.expand(_expr(f, xs)) for f in forms) if p != 0]
    if not polys:
        return None
    out = []
    for i in range(d):
        sub = {xs[k]: 0 for k in range(i)}
        sub[xs[i]] = 1
        rest = xs[i + 1:]
        chart = [p for p in (sp.expand(q.subs(sub)) for q in polys) if p != 0]
        if any(p.is_number for p in chart):
            continue                                   # a non-zero constant: no point in this chart
        if not chart:
            if rest:
                return None                            # the forms vanish on the whole chart
            out.append([sp.Integer(1)])
            continue
        pts = _shape_points(chart, rest)
        if pts is None:
            return None
        out.extend([sp.Integer(1)] + p for p in pts)
    vecs = []
    for i, p in zip([d - len(p) for p in out], out):
        v = np.zeros(d)
        v[i:] = [float(c) for c in p]
        vecs.append(v / np.linalg.norm(v))
    return vecs
