"""Real germs of any dimension in the common cases: products, smooth sheets, unions (:mod:`pinlocal.local` step 3).

For ``d >= 3`` kernel coordinates with no linear terms left, :func:`split_germ` decides the germ of
``V = {g = 0}`` when it is one of

1. **a product**: the equations fall into blocks in disjoint sets of variables (loops that share
   no joints decouple exactly; unused variables are free ``R`` factors).  Each block is a germ of
   lower dimension (:func:`pinlocal.local.germ._germ`), ``V`` is their product: dimensions add,
   a product piece is smooth iff its factors are;
2. **a quadratic lowest form** (one equation, :mod:`.germ_quadratic`): Morse lemma (non-degenerate)
   and splitting lemma ``g ~ Q(y) + h(z)`` (degenerate, any signature);
3. **smooth sheets**: every equation ``g_j`` of a block has a lowest-order form that is a product
   of pairwise independent real linear forms, ``G_j = c prod_i L_ji``, and the graded Hensel
   lifting ``g_j = U_j prod_i F_ji`` (``U_j`` a unit, ``F_ji = L_ji + O(|u|^2)``) has no obstruction
   through the available order; then ``V`` is the union over one factor per equation of
   ``{F_1i1 = ... = F_mim = 0}``, each a smooth germ of dimension ``d - m`` when the chosen linear
   forms are independent (required; pieces with equal tangent spaces are refused).  Two sheets of
   a flat parallelogram cross like this (``L_1 L_2 = ``the quadratic part);
4. **a union of hypersurface pieces** (one equation): the lowest form splits into pairwise coprime
   factors ``G = prod G_i`` (linear, quadratic, powers; :func:`.polyforms.factor_form`, exactly over
   ``Q`` or numerically with a reported residual), the lifting ``g = U prod F_i`` has no obstruction,
   and every ``{F_i = 0}`` is decided on its own: e.g. a plane meeting a cusp times a line
   (``z (y^2 - x^3)``: a smooth sheet and a non-smooth piece).

Everything else returns ``None`` (the caller tries the numerical lowest-form analysis or refuses).
Sheets and unions rest on the truncation (the Hensel obstructions vanish only through ``order``): the
germ carries sample points of every piece (:meth:`SplitGerm.samples`) so that the analysis can
Newton-project them onto the true ``V`` and report ``certified`` accordingly; a numerical factoring
is named in :attr:`SplitGerm.notes` with its residual.

Graded Hensel lifting: at total degree ``p + j`` the unknown homogeneous parts ``F_i^(p_i+j)`` and
``U^(j)`` enter linearly, ``sum_i F_i^(p_i+j) prod_{l != i} G_l + U^(j) G = g_(p+j) - known``; the
system is solved exactly (rationals) or by least squares with the relative consistency threshold
``Tolerances.membership``.  An inconsistent system is an obstruction (e.g. ``u1 u2 + u3^3``): no splitting.
"""
from __future__ import annotations

from itertools import product
from typing import Any, Callable, Sequence

import flint
import numpy as np

from ..linalg import numerical_rank
from ..rings import compose_terms, export, poly_dict, series_ring
from ..tolerances import Tolerances
from .germ_quadratic import morse, splitting_lemma
from .germ_types import Germ, HalfBranch, SplitGerm, _type_of, germ_components
from .polyforms import evaluator, factor_form, homogeneous, lowest, monomials, mul, zero_of

__all__ = ["SplitGerm", "split_germ", "germ_components", "hensel_factors", "product_germ", "obstruction_note"]


def _sequence(d: int, degrees: Sequence[int], dim: int) -> tuple[list, int]:
    """``dim K^i``: all of ``R^d`` below the lowest degree, one hyperplane family less per equation of degree ``<= i``."""
    top = max(degrees)
    seq = [(i, max(d - sum(1 for p in degrees if p <= i), dim)) for i in range(1, top + 1)]
    return seq, top


# ------------------------------------------------------------------ graded Hensel lifting

def hensel_factors(e: dict, d: int, order: int, exact: bool, tols: Tolerances,
                   obstruction: list | None = None, *, linear: bool = True,
                   report: list | None = None) -> list[dict] | None:
    """``e = U prod_i F_i`` through degree ``order`` with ``F_i = G_i + ...`` (module docstring), or ``None``.

    ``G = prod_i G_i`` is the factoring of the lowest form (:func:`.polyforms.factor_form`: over ``Q``,
    else numerically); ``linear``: every ``G_i`` must be a simple linear form (smooth sheets), else
    any pairwise coprime factors are lifted.  Returns the factors ``F_i`` as dicts (``F_i`` known
    through degree ``order - p + deg G_i``).  When the lowest form factors but the lifting is
    obstructed, the degree of the obstruction is appended to ``obstruction`` (if given); the
    :class:`~.polyforms.FormFactors` used is appended to ``report`` (if given).
    """
    p = lowest(e)
    G = homogeneous(e, p)
    ff = factor_form(G, d, exact, tols)
    if ff is None or (linear and not all(ff.linear)):
        return None
    if exact and not ff.exact:
        # irrational real factors (e.g. u1^2 - 2 u2^2): lift in floating point
        return hensel_factors({m: float(c) for m, c in e.items()}, d, order, False, tols, obstruction,
                              linear=linear, report=report)
    if report is not None:
        report.append(ff)
    zero = zero_of(exact)
    F = [dict(f) for f in ff.factors]
    degs = [lowest(f) for f in F]
    U = {(0,) * d: flint.fmpq(1) if exact else 1.0}
    prods_except = [_prod([F[l] for l in range(len(F)) if l != i], d, exact) for i in range(len(F))]
    if not _close(_prod(F, d, exact), G, exact, tols):
        return None
    R = series_ring(d, order, exact)
    xs = [R.var(i) for i in range(d)]
    for j in range(1, order - p + 1):
        N = p + j
        cur = _prod([U] + F, d, exact, R, xs)
        rhs = {m: e.get(m, zero) - cur.get(m, zero) for m in set(homogeneous(e, N)) | set(homogeneous(cur, N))}
        rows = monomials(d, N)
        rix = {m: i for i, m in enumerate(rows)}
        cols: list[tuple[int, tuple]] = []
        blocks = [(i, prods_except[i], degs[i] + j) for i in range(len(F))] + [(-1, G, j)]
        A = []
        for who, base, k in blocks:
            for mu in monomials(d, k):
                col = [zero] * len(rows)
                for m, c in base.items():
                    col[rix[tuple(a + b for a, b in zip(m, mu))]] += c
                A.append(col)
                cols.append((who, mu))
        b = [rhs.get(m, zero) for m in rows]
        sol = _solve(A, b, exact, tols)
        if sol is None:
            if obstruction is not None:
                obstruction.append(N)
            return None
        for (who, mu), v in zip(cols, sol):
            if v == 0:
                continue
            target = U if who < 0 else F[who]
            target[mu] = target.get(mu, zero) + v
    return F


def _prod(polys: Sequence[dict], d: int, exact: bool, R: Any = None, xs: Any = None) -> dict:
    if R is None:
        out = {(0,) * d: flint.fmpq(1) if exact else 1.0}
        for q in polys:
            out = mul(out, q)
        return out
    acc: Any = None
    for q in polys:
        s = compose_terms(q, xs, R)
        acc = s if acc is None else acc * s
    return poly_dict(export(acc, R), d)


def _close(a: dict, b: dict, exact: bool, tols: Tolerances) -> bool:
    keys = set(a) | set(b)
    if exact:
        return all(a.get(k, 0) == b.get(k, 0) for k in keys)
    scale = max([abs(float(v)) for v in b.values()] + [1e-300])
    return all(abs(float(a.get(k, 0.0)) - float(b.get(k, 0.0))) <= tols.membership * scale for k in keys)


def _solve(A_cols: list, b: list, exact: bool, tols: Tolerances) -> list | None:
    """A solution of ``A x = b`` (``A`` given by columns), ``None`` when inconsistent."""
    if exact:
        M = flint.fmpq_mat([[A_cols[c][r] for c in range(len(A_cols))] + [b[r]] for r in range(len(b))])
        R, rk = M.rref()
        ncol = len(A_cols)
        x = [flint.fmpq(0)] * ncol
        for i in range(rk):
            lead = next(j for j in range(ncol + 1) if R[i, j] != 0)
            if lead == ncol:
                return None                       # 0 = 1: an obstruction
            x[lead] = R[i, ncol]
        return x
    A = np.array(A_cols, dtype=float).T
    bb = np.array([float(v) for v in b])
    x, *_ = np.linalg.lstsq(A, bb, rcond=None)
    scale = max(float(np.max(np.abs(A))) * max(float(np.max(np.abs(x))), 1.0), float(np.max(np.abs(bb))), 1e-300)
    if float(np.max(np.abs(A @ x - bb))) > tols.membership * scale:
        return None
    return list(x)


# ------------------------------------------------------------------ numeric pieces

def _point_on(polys: Sequence[dict], lin: np.ndarray, d: int, s: float, rng) -> np.ndarray:
    """A point of ``{polys = 0}`` near ``s t`` with ``t`` a random unit tangent (``lin t = 0``); Gauss-Newton."""
    _, _, Vt = np.linalg.svd(lin)
    T = Vt[lin.shape[0]:].T
    t = T @ rng.normal(size=T.shape[1])
    u = s * t / np.linalg.norm(t)
    ev = evaluator(polys, d)
    for _ in range(40):
        v, Jv = ev(u)
        du = np.linalg.lstsq(Jv, -v, rcond=None)[0]
        u = u + du
        if np.linalg.norm(du) <= 1e-15 * max(s, 1e-300):
            break
    return u


# ------------------------------------------------------------------ the decisions

def _blocks(eqs: list[dict], d: int) -> list[list[int]]:
    """Variables grouped by the equations that connect them (union-find); free variables alone."""
    parent = list(range(d))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for e in eqs:
        used = sorted({i for m in e for i in range(d) if m[i]})
        for i in used[1:]:
            parent[find(i)] = find(used[0])
    groups: dict[int, list[int]] = {}
    for i in range(d):
        groups.setdefault(find(i), []).append(i)
    return sorted(groups.values())


def product_germ(factors: Sequence[tuple[list[int], Germ]], d: int, order: int, m_min: int) -> SplitGerm:
    """``V = prod_b V_b`` for blocks of variables ``b`` (module docstring, 1)."""
    comps = [germ_components(g) for _, g in factors]
    pieces = [{"dimension": sum(c["dimension"] for c in ch), "smooth": all(c["smooth"] for c in ch)}
              for ch in product(*comps)]
    dim = sum(g.local_dimension for _, g in factors)
    halves = []
    if dim == 1:
        for idx, g in factors:
            if g.local_dimension == 1 and not g.half_branches:     # a free (or smooth) line: u = +-tau e
                for sgn in (1.0, -1.0):
                    co = np.zeros((d, 2))
                    co[idx[0], 1] = sgn
                    halves.append(HalfBranch(co[:, 1].copy(), True, 1, co))
            for h in g.half_branches:
                co = np.zeros((d, h.coeffs.shape[1]))
                co[idx] = h.coeffs
                t = np.zeros(d)
                t[idx] = h.tangent
                halves.append(HalfBranch(t, h.smooth, h.ramification, co))

    def sampler(s: float, rng) -> list:
        per = [_factor_samples(idx, g, s, rng, d) for idx, g in factors]
        out = []
        for k in range(max(len(p) for p in per)):
            u = np.zeros(d)
            for p in per:
                u += p[k % len(p)]
            out.append(u)
        return out

    seq = [(i, dim if i >= m_min else d) for i in range(1, m_min + 1)]
    return SplitGerm(local_dimension=dim, half_branches=halves, type=_type_of(pieces), order=order,
                     min_order=m_min, cone_lines=[], cone_order=m_min, cone_dimension=dim, d=d, sequence=seq,
                     components=tuple(pieces), method="product", sampler=sampler,
                     notes=tuple(n for _, g in factors for n in getattr(g, "notes", ())))


def _factor_samples(idx: list[int], g: Germ, s: float, rng, d: int) -> list[np.ndarray]:
    """Sample points of a factor germ (in its block's variables ``idx``), embedded in ``R^d``."""
    if isinstance(g, SplitGerm) and g.sampler is not None:
        local = g.samples(s, int(rng.integers(1 << 30)))
    elif g.half_branches:
        local = [h.point(s) for h in g.half_branches]
    elif g.local_dimension > 0:          # smooth with no equations: any direction
        local = [s * rng.normal(size=len(idx)) / np.sqrt(len(idx))]
    else:
        local = [np.zeros(len(idx))]
    out = []
    for v in local:
        u = np.zeros(d)
        u[idx] = v
        out.append(u)
    return out


def _sheets(eqs: list[dict], d: int, order: int, exact: bool, tols: Tolerances) -> SplitGerm | None:
    """Complete intersection whose equations split into smooth sheets (module docstring, 2)."""
    m = len(eqs)
    if m >= d:
        return None
    facs, report = [], []
    for e in eqs:
        F = hensel_factors(e, d, order, exact, tols, report=report)
        if F is None:
            return None
        facs.append(F)
    choices = list(product(*[range(len(F)) for F in facs]))
    lins, spaces = [], []
    for ch in choices:
        Lm = np.array([[float(facs[j][ch[j]].get(tuple(1 if k == i else 0 for k in range(d)), 0))
                        for i in range(d)] for j in range(m)])
        if numerical_rank(Lm, tols.rank) < m:
            return None                  # a piece whose linear forms are dependent: not a smooth sheet
        P = np.linalg.svd(Lm)[2][:m]
        for Q in spaces:                 # two pieces with the same tangent space: not decided here
            if np.linalg.norm(P.T @ P - Q.T @ Q) <= tols.same_tangent:
                return None
        spaces.append(P)
        lins.append(Lm)
    dim = d - m
    comps = tuple({"dimension": dim, "smooth": True} for _ in choices)
    pieces = [([facs[j][ch[j]] for j in range(m)], Lm) for ch, Lm in zip(choices, lins)]

    def sampler(s: float, rng) -> list:
        return [_point_on(polys, Lm, d, s, rng) for polys, Lm in pieces]

    degrees = [lowest(e) for e in eqs]
    seq, top = _sequence(d, degrees, dim)
    typ = "regular" if len(choices) == 1 else "bifurcation"
    return SplitGerm(local_dimension=dim, half_branches=[], type=typ, order=order, min_order=min(degrees),
                     cone_lines=[], cone_order=top, cone_dimension=dim, d=d, sequence=seq, components=comps,
                     method="sheets", sampler=sampler, notes=_factoring_notes(report, tols))


def _factoring_notes(report: list, tols: Tolerances) -> tuple:
    """A note per lowest form factored numerically (what the pieces rest on, and its check)."""
    out = []
    for ff in report:
        if ff.exact:
            continue
        p = sum(lowest(f) for f in ff.factors)
        out.append(f"a lowest form of degree {p} was factored numerically into {len(ff.factors)} factors "
                   f"({sum(ff.linear)} linear): relative residual of the product {ff.residual:.1e} "
                   f"(tolerance {tols.membership:.0e}); the pieces are checked on the true V (Newton projection)")
    return tuple(out)


def _point_near(polys: Sequence[dict], d: int, s: float, rng, tries: int = 8) -> np.ndarray | None:
    """A point of ``{polys = 0}`` at distance between ``s / 4`` and ``4 s`` from 0 (Gauss-Newton from random
    points at distance ``s``), or ``None``."""
    ev = evaluator(polys, d)
    for _ in range(tries):
        u = rng.normal(size=d)
        u = s * u / np.linalg.norm(u)
        for _ in range(60):
            v, Jv = ev(u)
            du = np.linalg.lstsq(Jv, -v, rcond=None)[0]
            u = u + du
            if np.linalg.norm(du) <= 1e-15 * s:
                break
        if s / 4 <= np.linalg.norm(u) <= 4 * s and np.all(np.abs(ev(u)[0]) <= 1e-12 * s):
            return u
    return None


def _union(e: dict, d: int, order: int, exact: bool, tols: Tolerances, sub_germ: Callable) -> SplitGerm | None:
    """One equation whose lowest form splits into coprime factors ``G = prod G_i`` (not all simple linear):
    ``g = U prod F_i`` (graded Hensel lifting) and ``V = union of {F_i = 0}``, every piece decided on its
    own (``sub_germ``: linear ``G_i`` -> a smooth sheet, quadratic ones by the splitting lemma, ...)."""
    report: list = []
    F = hensel_factors(e, d, order, exact, tols, linear=False, report=report)
    if F is None:
        return None
    ff, p = report[-1], lowest(e)
    pieces = []
    for Fi in F:
        oi = order - p + lowest(Fi)            # the lifted factor is known through this degree
        Fi = {m: c for m, c in Fi.items() if sum(m) <= oi}
        if not ff.exact:
            top = max(abs(float(c)) for c in Fi.values())
            Fi = {m: float(c) for m, c in Fi.items() if abs(float(c)) > tols.zero * top}
        pieces.append((Fi, sub_germ([Fi], d, oi, ff.exact)))
    comps = [c for _, g in pieces for c in germ_components(g)]
    if any(c["dimension"] > 0 for c in comps):
        comps = [c for c in comps if c["dimension"] > 0]      # 0 lies on every other piece
    dim = max(c["dimension"] for c in comps)
    halves = [h for _, g in pieces if g.local_dimension == 1 for h in g.half_branches] if dim == 1 else []
    if any(c["smooth"] and c["dimension"] == d - 1 for c in comps):
        seq, top = _sequence(d, [p], d - 1)
        cdim, notes = d - 1, ()
    else:
        seq, top = [(i, d) for i in range(1, p)] + [(p, None)], p
        cdim = max(g.cone_dimension for _, g in pieces)
        notes = (f"the lowest form splits into {len(F)} coprime factors none of which is a smooth sheet: "
                 f"K^{p} is not decided",)

    def sampler(s: float, rng) -> list:
        out = []
        for Fi, g in pieces:
            if g.local_dimension == 0:
                continue
            if isinstance(g, SplitGerm) and g.sampler is not None:
                out.extend(g.samples(s, int(rng.integers(1 << 30))))
                continue
            u = _point_near([Fi], d, s, rng)
            if u is not None:
                out.append(u)
        return out
    notes = _factoring_notes(report, tols) + notes + tuple(n for _, g in pieces for n in getattr(g, "notes", ()))
    return SplitGerm(local_dimension=dim, half_branches=halves, type=_type_of(comps), order=order, min_order=p,
                     cone_lines=[], cone_order=top, cone_dimension=cdim, d=d, sequence=seq,
                     components=tuple(comps), method="union", sampler=sampler, notes=notes)


def split_germ(eqs: list[dict], d: int, order: int, exact: bool, tols: Tolerances,
               sub_germ: Callable[..., Germ]) -> Germ | None:
    """Decide ``{g = 0}`` in ``d >= 3`` variables in the common cases (module docstring), else ``None``.

    ``sub_germ(eqs, d, order, exact)`` decides a block of lower dimension or a factor (the package's
    germ dispatcher).
    """
    m_min = min(lowest(e) for e in eqs)
    blocks = _blocks(eqs, d)
    if len(blocks) > 1:
        factors = []
        for idx in blocks:
            sub = [{tuple(mm[i] for i in idx): c for mm, c in e.items()} for e in eqs
                   if any(mm[i] for mm in e for i in idx)]
            g = sub_germ(sub, len(idx), order, exact) if sub else None
            if g is None:       # a free block: smooth R^k factor
                g = SplitGerm(local_dimension=len(idx), half_branches=[], type="regular", order=order,
                              min_order=None, cone_lines=[], cone_order=1, cone_dimension=len(idx), d=len(idx),
                              components=({"dimension": len(idx), "smooth": True},), method="free")
            factors.append((idx, g))
        return product_germ(factors, d, order, m_min)
    if len(eqs) == 1 and lowest(eqs[0]) == 2:
        g = morse(eqs[0], d, order, exact, tols)
        if g is None:
            g = splitting_lemma(eqs[0], d, order, exact, tols)
        if g is not None:
            return g
    g = _sheets(eqs, d, order, exact, tols)
    if g is not None and g.local_dimension >= 2:
        return g
    if len(eqs) == 1:
        return _union(eqs[0], d, order, exact, tols, sub_germ)
    return None


def obstruction_note(eqs: list[dict], d: int, order: int, exact: bool, tols: Tolerances) -> str | None:
    """Why the sheets failed, for the refusal message: the degree at which a splitting is obstructed."""
    for k, e in enumerate(eqs):
        obs: list = []
        if hensel_factors(e, d, order, exact, tols, obs) is None and obs:
            return (f"the lowest form of bifurcation equation {k + 1} factors into smooth sheets but the "
                    f"splitting is obstructed at degree {obs[0]} (V is not a union of smooth sheets there)")
    return None
