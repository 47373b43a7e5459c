"""Real germs of any dimension in the common cases: products, smooth sheets, Morse (:mod:`pinlocal.local` step 3).

For ``d >= 3`` kernel coordinates with no linear terms left, :func:`split_germ` decides the germ of
``V = {g = 0}`` when it is one of

1. **a product**: the equations fall into blocks in disjoint sets of variables (loops that share
   no joints decouple exactly; unused variables are free ``R`` factors).  Each block is a germ of
   lower dimension (:func:`pinlocal.local.germ._germ`), ``V`` is their product: dimensions add,
   a product piece is smooth iff its factors are;
2. **smooth sheets**: every equation ``g_j`` of a block has a lowest-order form that is a product
   of pairwise independent real linear forms, ``G_j = c prod_i L_ji``, and the graded Hensel
   lifting ``g_j = U_j prod_i F_ji`` (``U_j`` a unit, ``F_ji = L_ji + O(|u|^2)``) has no obstruction
   through the available order; then ``V`` is the union over one factor per equation of
   ``{F_1i1 = ... = F_mim = 0}``, each a smooth germ of dimension ``d - m`` when the chosen linear
   forms are independent (required; pieces with equal tangent spaces are refused).  Two sheets of
   a flat parallelogram cross like this (``L_1 L_2 = ``the quadratic part);
3. **Morse with parameters**: one equation whose quadratic part is non-degenerate: definite ->
   ``{0}`` (2-determined, certified), indefinite with ``d >= 3`` -> a quadric cone (dimension
   ``d - 1``, one non-smooth piece); a quadratic part definite on its range of rank ``k < d``: the
   splitting lemma ``g ~ Q(y) + h(z)`` (:func:`_splitting_lemma`) -> smooth of dimension ``d - k`` when
   ``h`` vanishes through the order, isolated when the lowest form of ``h`` is definite of the sign of ``Q``.

Everything else returns ``None`` (the caller tries the numerical lowest-form analysis or refuses).
Sheets rest on the truncation (the Hensel obstructions vanish only through ``order``): the germ
carries sample points of every piece (:meth:`SplitGerm.samples`) so that the analysis can
Newton-project them onto the true ``V`` and report ``certified`` accordingly.

Graded Hensel lifting: at total degree ``p + j`` the unknown homogeneous parts ``F_ji^(j+1)`` and
``U_j^(j)`` enter linearly, ``sum_i F^(j+1)_i prod_{l != i} L_l + U^(j) G = g_(p+j) - known``; the
system is solved exactly (rationals) or by least squares with the relative consistency threshold
``Tolerances.membership``.  An inconsistent system is an obstruction (e.g. ``u1 u2 + u3^3``): no splitting.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations_with_replacement, product
from typing import Any, Callable, Sequence

import flint
import numpy as np

from ..linalg import exact_rank, numerical_rank
from ..rings import compose_terms, export, poly_dict, series_ring, to_fmpq
from ..tolerances import Tolerances
from .germ_types import Germ

__all__ = ["SplitGerm", "split_germ", "germ_components", "hensel_factors", "product_germ", "obstruction_note"]


@dataclass(frozen=True)
class SplitGerm(Germ):
    """A :class:`Germ` decided by :func:`split_germ`, with its pieces.

    Attributes
    ----------
    components : tuple of dict
        ``{"dimension": int, "smooth": bool}`` per local irreducible piece (SPEC 5.2).
    method : str
        ``"morse"`` (finitely determined: certified by the quadratic part), ``"sheets"`` or
        ``"product"`` (through the truncation order: to be confirmed on the true ``V``).
    sampler : callable or None
        ``sampler(s, rng)`` -> list of points ``u`` (shape ``(d,)``), at least one on every piece,
        at distance about ``s`` from 0, solving the truncated equations of that piece.
    """

    components: tuple = ()
    method: str = ""
    sampler: Callable | None = field(default=None, repr=False, compare=False)

    def samples(self, s: float, seed: int = 0) -> list:
        return [] if self.sampler is None else self.sampler(float(s), np.random.default_rng(seed))


def germ_components(g: Germ) -> list[dict]:
    """Local irreducible pieces ``(dimension, smooth)`` of a germ (SPEC 5.2 ``components``).

    A real analytic curve germ is a union of irreducible branches, each made of two real
    half-branches (it is homeomorphic to a line through 0), smooth or not.
    """
    if isinstance(g, SplitGerm) and g.components:
        return [dict(c) for c in g.components]
    if g.type == "isolated" or g.local_dimension == 0:
        return [{"dimension": 0, "smooth": True}]
    if g.local_dimension == 1 and g.half_branches:
        smooth = sum(1 for h in g.half_branches if h.smooth)
        rough = len(g.half_branches) - smooth
        return ([{"dimension": 1, "smooth": True}] * (smooth // 2)
                + [{"dimension": 1, "smooth": False}] * max(rough // 2, 1 if rough else 0))
    return [{"dimension": g.local_dimension, "smooth": g.type == "regular"}]


def _type_of(components: Sequence[dict]) -> str:
    if all(c["dimension"] == 0 for c in components):
        return "isolated"
    if all(c["smooth"] for c in components):
        return "regular" if len(components) == 1 else "bifurcation"
    if max(c["dimension"] for c in components) == 1:
        return "cusp"
    return "singular"


def _sequence(d: int, degrees: Sequence[int], dim: int) -> tuple[list, int]:
    """``dim K^i``: all of ``R^d`` below the lowest degree, one hyperplane family less per equation of degree ``<= i``."""
    top = max(degrees)
    seq = [(i, max(d - sum(1 for p in degrees if p <= i), dim)) for i in range(1, top + 1)]
    return seq, top


# ------------------------------------------------------------------ polynomials as dicts

def _homogeneous(e: dict, k: int) -> dict:
    return {m: c for m, c in e.items() if sum(m) == k}


def _lowest(e: dict) -> int:
    return min(sum(m) for m in e)


def _mul(a: dict, b: dict) -> dict:
    out: dict = {}
    for ma, ca in a.items():
        for mb, cb in b.items():
            m = tuple(x + y for x, y in zip(ma, mb))
            out[m] = out.get(m, 0) + ca * cb
    return {m: c for m, c in out.items() if c != 0}


def _monomials(d: int, k: int) -> list[tuple]:
    out = []
    for idx in combinations_with_replacement(range(d), k):
        e = [0] * d
        for i in idx:
            e[i] += 1
        out.append(tuple(e))
    return out


# ------------------------------------------------------------------ factoring the lowest form

def _linear_factors(G: dict, d: int, tols: Tolerances) -> list[list] | None:
    """Floating quadratic ``G = L_1 L_2`` (rank 2, signature (1, 1)) as two coefficient lists, or ``None``."""
    if sum(next(iter(G))) != 2:
        return None
    S = _symmetric(G, d)
    w, V = np.linalg.eigh(S)
    big = max(float(np.max(np.abs(w))), 1e-300)
    nz = [i for i in range(d) if abs(w[i]) > tols.rank * big]
    if len(nz) != 2 or w[nz[0]] * w[nz[1]] >= 0:
        return None
    a, b = (nz[0], nz[1]) if w[nz[0]] > 0 else (nz[1], nz[0])
    ya, yb = V[:, a] * np.sqrt(w[a]), V[:, b] * np.sqrt(-w[b])
    return [list(ya - yb), list(ya + yb)]


def _symmetric(G: dict, d: int) -> np.ndarray:
    """The symmetric matrix ``S`` of a quadratic form, ``G(u) = u^T S u`` (floats)."""
    S = np.zeros((d, d))
    for m, c in G.items():
        idx = [i for i in range(d) for _ in range(m[i])]
        if idx[0] == idx[1]:
            S[idx[0], idx[0]] += float(c)
        else:
            S[idx[0], idx[1]] += float(c) / 2
            S[idx[1], idx[0]] += float(c) / 2
    return S


def _rational_factors(G: dict, d: int) -> list[list] | None:
    """Factor an exact form over Q into linear forms (sympy), pairwise independent, else ``None``."""
    import sympy as sp
    xs = sp.symbols(f"u1:{d + 1}")
    expr = sum(sp.Rational(int(c.p), int(c.q)) * sp.Mul(*[x ** k for x, k in zip(xs, m)]) for m, c in G.items())
    const, facs = sp.factor_list(sp.expand(expr), *xs)
    out = []
    for f, mult in facs:
        P = sp.Poly(f, *xs)
        if P.total_degree() != 1 or mult != 1:
            return None
        out.append([to_fmpq(P.coeff_monomial(x)) for x in xs])
    out[0] = [to_fmpq(const) * v for v in out[0]]
    for i in range(len(out)):
        for j in range(i):
            if exact_rank([out[i], out[j]]) < 2:
                return None
    return out


# ------------------------------------------------------------------ graded Hensel lifting

def hensel_factors(e: dict, d: int, order: int, exact: bool, tols: Tolerances,
                   obstruction: list | None = None) -> list[dict] | None:
    """``e = U prod_i F_i`` through degree ``order`` with ``F_i = L_i + ...`` (module docstring), or ``None``.

    Returns the factors ``F_i`` as dicts (known through degree ``order - p + 1``).  When the lowest
    form factors but the lifting is obstructed, the degree of the obstruction is appended to
    ``obstruction`` (if given).
    """
    p = _lowest(e)
    G = _homogeneous(e, p)
    L = _rational_factors(G, d) if exact else _linear_factors(G, d, tols)
    if L is None and exact and p == 2:
        # irrational tangent data (e.g. u1^2 - 2 u2^2): lift in floating point
        return hensel_factors({m: float(c) for m, c in e.items()}, d, order, False, tols, obstruction)
    if L is None:
        return None
    unit = (lambda v: to_fmpq(v)) if exact else float
    zero = flint.fmpq(0) if exact else 0.0
    F = [{tuple(1 if k == i else 0 for k in range(d)): unit(c) for i, c in enumerate(row) if c != 0} for row in L]
    U = {(0,) * d: unit(1)}
    prods_except = [_prod([F[l] for l in range(len(F)) if l != i], d, exact) for i in range(len(F))]
    Gp = _prod(F, d, exact)
    if not _close(Gp, G, exact, tols):
        return None
    R = series_ring(d, order, exact)
    xs = [R.var(i) for i in range(d)]
    for j in range(1, order - p + 1):
        N = p + j
        cur = _prod([U] + F, d, exact, R, xs)
        rhs = {m: e.get(m, zero) - cur.get(m, zero) for m in set(_homogeneous(e, N)) | set(_homogeneous(cur, N))}
        rows = _monomials(d, N)
        rix = {m: i for i, m in enumerate(rows)}
        cols: list[tuple[int, tuple]] = []
        blocks = [(i, prods_except[i], j + 1) for i in range(len(F))] + [(-1, G, j)]
        A = []
        for who, base, k in blocks:
            for mu in _monomials(d, k):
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
            out = _mul(out, q)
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

def _evaluator(polys: Sequence[dict], d: int) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Values and Jacobian (shapes ``(m,)``, ``(m, d)``) of truncated polynomials at ``u``."""
    data = []
    for q in polys:
        E = np.array(list(q.keys()), dtype=float).reshape(-1, d)
        c = np.array([float(v) for v in q.values()])
        data.append((E, c))

    def ev(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        vals, jac = [], []
        for E, c in data:
            mon = np.prod(u[None, :] ** E, axis=1)
            vals.append(mon @ c)
            g = np.zeros(d)
            for k in range(d):
                Ek = E.copy()
                ck = Ek[:, k].copy()
                Ek[:, k] = np.maximum(Ek[:, k] - 1, 0)
                g[k] = (np.prod(u[None, :] ** Ek, axis=1) * ck) @ c
            jac.append(g)
        return np.array(vals), np.array(jac)
    return ev


def _point_on(polys: Sequence[dict], lin: np.ndarray, d: int, s: float, rng) -> np.ndarray:
    """A point of ``{polys = 0}`` near ``s t`` with ``t`` a random unit tangent (``lin t = 0``); Gauss-Newton."""
    _, _, Vt = np.linalg.svd(lin)
    T = Vt[lin.shape[0]:].T
    t = T @ rng.normal(size=T.shape[1])
    u = s * t / np.linalg.norm(t)
    ev = _evaluator(polys, d)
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
    from .germ_types import HalfBranch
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
    return SplitGerm(dim, halves, _type_of(pieces), order, m_min, [], m_min, dim, d, sequence=seq,
                     components=tuple(pieces), method="product", sampler=sampler)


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


def _morse(e: dict, d: int, order: int, exact: bool, tols: Tolerances) -> SplitGerm | None:
    """One equation with a non-degenerate quadratic part (module docstring, 3)."""
    G = _homogeneous(e, 2)
    S = _symmetric(G, d)
    if exact:
        import sympy as sp
        M = sp.Matrix(d, d, lambda i, j: 0)
        for m, c in G.items():
            idx = [i for i in range(d) for _ in range(m[i])]
            v = sp.Rational(int(c.p), int(c.q))
            if idx[0] == idx[1]:
                M[idx[0], idx[0]] += v
            else:
                M[idx[0], idx[1]] += v / 2
                M[idx[1], idx[0]] += v / 2
        if M.rank() < d:
            return None
    w = np.linalg.eigvalsh(S)
    big = max(float(np.max(np.abs(w))), 1e-300)
    if numerical_rank(S, tols.rank) < d or np.min(np.abs(w)) <= tols.rank * big:
        return None
    pos, neg = int(np.sum(w > 0)), int(np.sum(w < 0))
    if pos == 0 or neg == 0:
        return SplitGerm(0, [], "isolated", order, 2, [], 2, 0, d, sequence=[(1, d), (2, 0)],
                         components=({"dimension": 0, "smooth": True},), method="morse")
    comps = ({"dimension": d - 1, "smooth": False},)
    return SplitGerm(d - 1, [], "singular", order, 2, [], 2, d - 1, d, sequence=[(1, d), (2, d - 1)],
                     components=comps, method="morse")


def _sheets(eqs: list[dict], d: int, order: int, exact: bool, tols: Tolerances) -> SplitGerm | None:
    """Complete intersection whose equations split into smooth sheets (module docstring, 2)."""
    m = len(eqs)
    if m >= d:
        return None
    facs = []
    for e in eqs:
        F = hensel_factors(e, d, order, exact, tols)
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

    degrees = [_lowest(e) for e in eqs]
    seq, top = _sequence(d, degrees, dim)
    typ = "regular" if len(choices) == 1 else "bifurcation"
    return SplitGerm(dim, [], typ, order, min(degrees), [], top, dim, d, sequence=seq,
                     components=comps, method="sheets", sampler=sampler)


def split_germ(eqs: list[dict], d: int, order: int, exact: bool, tols: Tolerances,
               sub_germ: Callable[[list[dict], int], Germ]) -> Germ | None:
    """Decide ``{g = 0}`` in ``d >= 3`` variables in the common cases (module docstring), else ``None``.

    ``sub_germ(eqs, d)`` decides a block of lower dimension (the package's germ dispatcher).
    """
    m_min = min(_lowest(e) for e in eqs)
    blocks = _blocks(eqs, d)
    if len(blocks) > 1:
        factors = []
        for idx in blocks:
            sub = [{tuple(mm[i] for i in idx): c for mm, c in e.items()} for e in eqs
                   if any(mm[i] for mm in e for i in idx)]
            g = sub_germ(sub, len(idx)) if sub else None
            if g is None:       # a free block: smooth R^k factor
                g = SplitGerm(len(idx), [], "regular", order, None, [], 1, len(idx), len(idx),
                              components=({"dimension": len(idx), "smooth": True},), method="free")
            factors.append((idx, g))
        return product_germ(factors, d, order, m_min)
    if len(eqs) == 1 and _lowest(eqs[0]) == 2:
        g = _morse(eqs[0], d, order, exact, tols)
        if g is None:
            g = _splitting_lemma(eqs[0], d, order, tols)
        if g is not None:
            return g
    g = _sheets(eqs, d, order, exact, tols)
    if g is not None and g.local_dimension >= 2:
        return g
    return None


def _derivative(e: dict, i: int) -> dict:
    out = {}
    for m, c in e.items():
        if m[i]:
            mm = list(m)
            mm[i] -= 1
            out[tuple(mm)] = c * m[i]
    return out


def _splitting_lemma(e: dict, d: int, order: int, tols: Tolerances) -> SplitGerm | None:
    """One equation, quadratic part definite on its range of rank ``0 < k < d`` (Morse lemma with parameters).

    In orthonormal eigen-coordinates ``u = V y + N z`` the critical points in ``y`` form the smooth graph
    ``y = phi(z)`` (implicit function theorem on ``dg/dy = 0``, series in ``z``) and
    ``g ~ Q(y) + h(z)`` with ``h(z) = g(phi(z), z)``.  ``Q`` definite, so ``V = {Q(y) = -h(z)}``:
    ``h = 0`` through the order -> ``V = {y = phi(z)}`` smooth of dimension ``d - k`` (truncation: sampled
    for the check on the true ``V``); a lowest form of ``h`` that is definite (``d - k = 1``: an even power;
    a quadratic form) of the sign of ``Q`` -> isolated.  Anything else: ``None``.
    """
    S = _symmetric(_homogeneous(e, 2), d)
    w, W = np.linalg.eigh(S)
    big = max(float(np.max(np.abs(w))), 1e-300)
    rng_ = [i for i in range(d) if abs(w[i]) > tols.rank * big]
    ker = [i for i in range(d) if i not in rng_]
    k = len(rng_)
    if not 0 < k < d or (np.any(w[rng_] > 0) and np.any(w[rng_] < 0)):
        return None
    sign = 1.0 if w[rng_[0]] > 0 else -1.0
    T = np.hstack([W[:, rng_], W[:, ker]])                  # u = T (y; z)
    R = series_ring(d, order, False)
    lin = []
    for i in range(d):
        acc: Any = 0
        for j in range(d):
            if abs(T[i, j]) > 0:
                acc = acc + R.var(j) * float(T[i, j])
        lin.append(acc)
    G = poly_dict(export(compose_terms({m: float(c) for m, c in e.items()}, lin, R), R), d)
    G = {m: c for m, c in G.items() if abs(c) > tols.zero * max(abs(v) for v in G.values())}
    dz = d - k
    Rz = series_ring(dz, order, False)
    zs = [Rz.var(l) for l in range(dz)]
    ys: list = [0] * k
    grads = [_derivative(G, j) for j in range(k)]
    for _ in range(order):
        args = ys + zs
        vals = [compose_terms(gj, args, Rz) for gj in grads]
        ys = [ys[j] - vals[j] * (1.0 / (2 * w[rng_[j]])) if not isinstance(vals[j], (int, float)) else ys[j]
              for j in range(k)]
    h = poly_dict(export(compose_terms(G, ys + zs, Rz), Rz), dz)
    scale = max(abs(float(v)) for v in e.values())
    h = {m: c for m, c in h.items() if abs(c) > tols.zero * scale and sum(m) >= 1}
    phi = [poly_dict(export(y, Rz), dz) if not isinstance(y, (int, float)) else {} for y in ys]
    if not h:
        def sampler(s: float, rng) -> list:
            z = rng.normal(size=dz)
            z = s * z / np.linalg.norm(z)
            y = np.array([sum(c * np.prod(z ** np.array(m)) for m, c in p.items()) for p in phi])
            return [T @ np.concatenate([y, z])]
        halves = []
        if dz == 1:                    # the smooth curve u(tau) = T (phi(tau), tau), both half-branches
            from .germ_types import HalfBranch
            co = np.zeros((d, order + 1))
            for j, pj in enumerate(phi):
                for m, c in pj.items():
                    if m[0] <= order:
                        co[:, m[0]] += T[:, j] * float(c)
            co[:, 1] += T[:, k]
            sgn = (-1.0) ** np.arange(order + 1)
            t = co[:, 1] / np.linalg.norm(co[:, 1])
            halves = [HalfBranch(t, True, 1, co), HalfBranch(-t, True, 1, co * sgn)]
        return SplitGerm(dz, halves, "regular", order, 2, [], 1, dz, d, sequence=[(1, d), (2, dz)],
                         components=({"dimension": dz, "smooth": True},), method="sheets", sampler=sampler)
    p = min(sum(m) for m in h)
    H = {m: c for m, c in h.items() if sum(m) == p}
    definite = False
    if dz == 1:
        c = next(iter(H.values()))
        definite = p % 2 == 0 and c * sign > 0
    elif p == 2:
        ev = np.linalg.eigvalsh(_symmetric(H, dz)) * sign
        definite = bool(np.min(ev) > tols.rank * max(float(np.max(np.abs(ev))), 1e-300))
    if definite:
        return SplitGerm(0, [], "isolated", order, 2, [], p, 0, d, sequence=[(i, dz if i < p else 0)
                                                                            for i in range(1, p + 1)],
                         components=({"dimension": 0, "smooth": True},), method="morse")
    return None


def obstruction_note(eqs: list[dict], d: int, order: int, exact: bool, tols: Tolerances) -> str | None:
    """Why the sheets failed, for the refusal message: the degree at which a splitting is obstructed."""
    for k, e in enumerate(eqs):
        obs: list = []
        if hensel_factors(e, d, order, exact, tols, obs) is None and obs:
            return (f"the lowest form of bifurcation equation {k + 1} factors into smooth sheets but the "
                    f"splitting is obstructed at degree {obs[0]} (V is not a union of smooth sheets there)")
    return None
