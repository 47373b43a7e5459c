"""Rank strata L_k near q0 (seed eqs. Lk, Lknu, Kki) and the kinematic-singularity decision.

``L_k`` is the set of points of ``V`` where ``rank J < k``.  The seed writes it with all
``C(6 gamma, k) C(n, k)`` ``k``-minors of ``J`` (eq. Lk) and approximates it by eq. Lknu.
pinlocal answers with an equivalent, much smaller system:

1. **Reduced rows.**  The columns of ``J_l(q)`` lie in the screw algebra ``A_l`` of loop ``l``
   for every ``q`` (:mod:`pinlocal.minors`).  Choosing ``dim A_l`` coordinate rows ``R_l`` on
   which ``A_l`` projects isomorphically, the remaining rows of ``J_l`` are constant linear
   combinations of those; so ``J_hat`` (rows ``R_l`` of every loop) has the same row span over
   the constants as ``J`` and the same ideals of ``k``-minors (Cauchy-Binet both ways).
2. **Schur complement.**  With an invertible ``r x r`` block ``A = J_hat[I, K]`` of
   ``J_hat(q0)`` (``r = rank J(q0)``; exact rref, or QR with pivoting in floats),
   ``J_hat = [[A, B], [C, D]]`` and ``S = D - C A^{-1} B`` near ``q0``:
   ``rank J = r + rank S``, so ``rank J < k`` iff all ``(k - r)``-minors of ``S`` vanish.
   The ideal of the ``k``-minors of ``J`` equals the ideal of the ``(k - r)``-minors of ``S``
   in the local ring (row/column operations with analytic invertible matrices,
   ``diag(A, 1)`` factored out).  ``S(x)`` is computed as a truncated power series from the
   engine's ``J(q0 + x) = sum_a d^a J(x) / a!`` (eq. dSk), with ``A^{-1} B`` by the fixed-point
   iteration ``Y <- A0^{-1} (B - A1 Y)`` (one degree gained per step).
3. **In kernel coordinates.**  With the Lyapunov-Schmidt reduction ``x = x(u)``, ``V = x({g = 0})``
   (:func:`pinlocal.local.reduce`), ``L_k`` corresponds to ``{g = 0, minors_{k-r}(S(x(u))) = 0}``
   (the minors are taken after composing, composition being a ring homomorphism), whose real
   germ (:func:`pinlocal.local.germ`) gives the local dimension, and whose cone sequence
   (:func:`pinlocal.cones.tangent_cone`) gives ``K^{k,i}`` (eq. Kki): the contact order of an arc
   with an ideal does not depend on the generators, and the arcs of ``V`` are the arcs of
   ``{g = 0}`` carried by ``x(u)``.

Kinematic singularity (seed section 2): the differential DOF ``n - rank J`` is not locally
constant on ``V``, i.e. ``V`` near ``q0`` is not contained in ``L_{r+1}``.  Decided as: no
(``r = d_max``, rank cannot rise); no (``V = {q0}``); yes when ``dim L_{r+1} < dim V``; for
curves branch by branch (every half-branch of ``V`` must be one of ``L_{r+1}``, which is a
subgerm); for ``dim >= 2`` when ``g`` vanishes (``V`` is the smooth image of ``x(u)``) by
whether the composed Schur entries vanish; otherwise undecided (``None``).

The seed's literal formulation (eq. Lknu with all structurally non-zero minors) is
:func:`lk_system`; tests check that both give the same germ.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations
from math import comb, factorial
from typing import Any, Sequence

import flint
import numpy as np

from .errors import UnsupportedError
from .linalg import exact_rank, numerical_rank, pivots, rref_pivots
from .maxrank import max_rank as _max_rank
from .mechanism import Mechanism
from .minors import JacobianSeries, jacobian_series, minor_differentials, seed_minor_count, structure
from .rings import FPoly, SeriesOps, export
from .rings.ops import PolyOps
from .tolerances import DEFAULT_TOL, Tolerances

__all__ = ["SchurSeries", "schur_complement", "schur_in_u", "StrataResult", "rank_strata", "stratum_equations",
           "LkSystem", "lk_system", "minors_in_u", "StratumCone", "stratum_cone"]


# --------------------------------------------------------------------------
# Schur complement series
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class SchurSeries:
    """``S(x) = D - C A^{-1} B`` of the reduced Jacobian, truncated at ``order`` (module docstring).

    Attributes
    ----------
    rank : int
        ``r = rank J(q0)``.
    rows : tuple of int
        Global rows of ``J`` kept (``J_hat``), ``sum_l dim A_l`` of them.
    pivot_rows, pivot_cols : tuple of int
        ``I`` (global rows) and ``K`` (joints) of the invertible block.
    S_rows, S_cols : tuple of int
        Global rows / joints indexing ``S``.
    S : list of list
        Entries: ring elements in ``x1..xn`` (``fmpq_mpoly`` or ``FPoly``), no constant term.
    exact : bool
    order : int
    series : JacobianSeries
    """

    rank: int
    rows: tuple
    pivot_rows: tuple
    pivot_cols: tuple
    S_rows: tuple
    S_cols: tuple
    S: list
    exact: bool
    order: int
    series: JacobianSeries

    def equation_count(self, k: int) -> int:
        """Number of ``(k - r)``-minors of ``S`` (the equations of ``L_k`` besides ``V``'s)."""
        p = k - self.rank
        if p <= 0:
            return 0
        return comb(len(self.S_rows), p) * comb(len(self.S_cols), p)


def _pivots_exact(M: list[list]) -> list[int]:
    """Pivot columns of a rational matrix given as nested lists (:func:`pinlocal.linalg.rref_pivots`)."""
    if not M or not M[0]:
        return []
    return rref_pivots(flint.fmpq_mat(M))


def _pivot_block(js: JacobianSeries, tol: float):
    """Reduced rows ``J_hat``, the invertible block ``(I, K)`` of ``J_hat(q0)`` and ``r``."""
    C0 = js.constant_matrix()
    return _pivot_block_of(js.mechanism, js.exact, C0, tol) + (C0,)


def _pivot_block_of(mech: Mechanism, exact: bool, C0: list[list], tol: float) -> tuple:
    """``(rows, rows_p, cols_p, S_rows, S_cols, r)`` of :func:`_pivot_block` from ``C0 = J(q0)``."""
    st = structure(mech, exact=exact, tol=tol)
    rows = []
    for l, dl in enumerate(st.algebra_dims):
        if dl:
            rows.extend(st.row_sets[l][dl][0])
    rows = sorted(rows)
    n = mech.n
    Jh0 = [[C0[i][j] for j in range(n)] for i in rows]
    if exact:
        cols_p = _pivots_exact(Jh0)
        r = len(cols_p)
        rows_p = sorted(rows[i] for i in _pivots_exact([[Jh0[i][j] for i in range(len(rows))] for j in cols_p])) \
            if r else []
    else:
        A = np.array(Jh0, dtype=float).reshape(len(rows), n)
        r = numerical_rank(A, tol)
        cols_p = pivots(A, r, exact=False)
        rows_p = sorted(rows[i] for i in pivots(A[:, cols_p].T, r, exact=False))
    S_rows = tuple(i for i in rows if i not in rows_p)
    S_cols = tuple(j for j in range(n) if j not in cols_p)
    return tuple(rows), tuple(rows_p), tuple(cols_p), S_rows, S_cols, r


def _schur(ops: Any, Jx: Any, C0: list[list], rows_p: Sequence[int], cols_p: Sequence[int],
           S_rows: Sequence[int], S_cols: Sequence[int], order: int, exact: bool) -> list[list]:
    """``D - C A^{-1} B`` with ``A^{-1} B`` by ``Y <- A0^{-1} (B - A1 Y)`` (``order`` steps).

    ``Jx[i][j]`` are truncated series in the ring of ``ops`` (``zero, is_zero, scale, mul,
    without_constant``); ``C0`` is ``J(q0)``.
    """
    r = len(cols_p)
    if not r:
        return [[Jx[i][j] for j in S_cols] for i in S_rows]
    A0 = [[C0[i][j] for j in cols_p] for i in rows_p]
    if exact:
        A0inv_m = flint.fmpq_mat([[flint.fmpq(v) for v in row] for row in A0]).inv()
        A0inv = [[A0inv_m[i, j] for j in range(r)] for i in range(r)]
    else:
        A0inv = np.linalg.inv(np.array(A0, dtype=float)).tolist()
    A1 = [[ops.without_constant(Jx[i][j]) for j in cols_p] for i in rows_p]
    B = [[Jx[i][j] for j in S_cols] for i in rows_p]
    Y = _const_mul(ops, A0inv, B)
    for _ in range(order):               # one more correct degree per step
        AY = _mat_mul(ops, A1, Y)
        Y = _const_mul(ops, A0inv, [[B[i][j] - AY[i][j] for j in range(len(S_cols))] for i in range(r)])
    CY = _mat_mul(ops, [[Jx[i][j] for j in cols_p] for i in S_rows], Y)
    # no constant term by construction (rank J(q0) = r); drop rounding residue in floats
    return [[ops.without_constant(Jx[i][j] - CY[a][b]) for b, j in enumerate(S_cols)]
            for a, i in enumerate(S_rows)]


def schur_complement(mechanism: Mechanism, order: int, *, q: Sequence[float] | None = None,
                     tol: float | None = None, series: JacobianSeries | None = None) -> SchurSeries:
    """Truncated Schur complement of ``J(q0 + x)`` around an invertible ``r x r`` block (module docstring, 1-2).

    Parameters
    ----------
    mechanism : Mechanism
        Parameters are substituted by their values.
    order : int
        Truncation degree in ``x``.
    q : array_like (n,), optional
    tol : float, optional
        Relative rank tolerance in floating mode (singular values below ``tol * s_max``).

    Examples
    --------
    >>> import pinlocal
    >>> s = schur_complement(pinlocal.load(pinlocal.model_path("double_watt")), 2)
    >>> s.rank, len(s.S_rows), len(s.S_cols), s.equation_count(9)
    (8, 1, 2, 2)
    """
    tol = DEFAULT_TOL if tol is None else tol
    mech = mechanism.substituted() if mechanism.parameters else mechanism
    js = series if series is not None else jacobian_series(mech, order, q=q)
    rows, rows_p, cols_p, S_rows, S_cols, r, C0 = _pivot_block(js, tol)
    S = _schur(js.ops.truncated(order), js.taylor(order), C0, rows_p, cols_p, S_rows, S_cols, order, js.exact)
    return SchurSeries(rank=r, rows=rows, pivot_rows=rows_p, pivot_cols=cols_p,
                       S_rows=S_rows, S_cols=S_cols, S=S, exact=js.exact, order=order, series=js)


def _const_mul(ops: Any, M: list[list], P: list[list]) -> list[list]:
    """Constant matrix times polynomial matrix."""
    out = []
    for i in range(len(M)):
        row = []
        for j in range(len(P[0]) if P else 0):
            acc = ops.zero()
            for t in range(len(P)):
                c = M[i][t]
                if c != 0 and not ops.is_zero(P[t][j]):
                    acc = acc + ops.scale(P[t][j], c)
            row.append(acc)
        out.append(row)
    return out


def _mat_mul(ops: Any, P: list[list], Q: list[list]) -> list[list]:
    out = []
    for i in range(len(P)):
        row = []
        for j in range(len(Q[0]) if Q else 0):
            acc = ops.zero()
            for t in range(len(Q)):
                a, b = P[i][t], Q[t][j]
                if not ops.is_zero(a) and not ops.is_zero(b):
                    acc = acc + ops.mul(a, b)
            row.append(acc)
        out.append(row)
    return out


# --------------------------------------------------------------------------
# equations in the kernel coordinates u
# --------------------------------------------------------------------------

def _clean_float(p: FPoly, atol: float) -> FPoly:
    out = {}
    for d, v in p.c.items():
        w = np.where(np.abs(v) <= atol, 0.0, v)
        if np.any(w):
            out[d] = w
    return FPoly(p.m, out)


def schur_in_u(reduction: Any, tol: float, atol: float = 0.0) -> tuple[list, tuple, tuple, int]:
    """``S(x(u))``: the Schur complement formed directly on ``J_hat(x(u))`` (u-series, small ``d``).

    Composition with ``x = x(u)`` is a ring homomorphism, so this is the composed
    :func:`schur_complement`; working in the ``d`` kernel variables keeps every product small.
    ``J_hat(x(u))`` comes from the engine run on ``x(u)`` (:meth:`Reduction.jacobian_in_u`), the
    products are the series ring's truncated ones.

    Returns
    -------
    (S, S_rows, S_cols, r)
    """
    K = reduction.order
    Ju, C0, R = reduction.jacobian_in_u()
    rows, rows_p, cols_p, S_rows, S_cols, r = _pivot_block_of(reduction.mechanism, reduction.exact, C0, tol)
    S = _schur(SeriesOps(R), Ju, C0, rows_p, cols_p, S_rows, S_cols, K, reduction.exact)
    S = [[export(e, R) for e in row] for row in S]
    if not reduction.exact:
        S = [[_clean_float(e, atol) for e in row] for row in S]
    return S, S_rows, S_cols, r


def minors_in_u(reduction: Any, S: Sequence[Sequence[Any]], p: int, atol: float = 0.0,
                composed: bool = False) -> list:
    """All non-zero ``p``-minors of ``S(x(u))``, truncated at the reduction's order.

    ``S`` holds polynomials in ``x`` (each entry is composed with ``x = x(u)`` once,
    :meth:`Reduction.compose`) or, with ``composed``, series in ``u`` already; the minors
    are formed in ``u``.  Floating coefficients ``<= atol`` are zero.
    """
    K = reduction.order
    U = PolyOps(reduction.exact, reduction.d, K=K)
    comp = [list(row) for row in S] if composed else [[reduction.compose(e) for e in row] for row in S]
    if not reduction.exact:
        comp = [[_clean_float(e, atol) for e in row] for row in comp]
    m = len(comp)
    ncol = len(comp[0]) if m else 0
    out = []
    for rs in combinations(range(m), p):
        for cs in combinations(range(ncol), p):
            M = [[comp[i][j] for j in cs] for i in rs]
            dm = _det_trunc(M, U)
            if not reduction.exact:
                dm = _clean_float(dm, atol)
            if not U.is_zero(dm):
                out.append(dm)
    return out


def _det_trunc(M: list[list], U: PolyOps) -> Any:
    """Division-free determinant with truncated products (cofactor expansion, small p)."""
    k = len(M)
    if k == 1:
        return M[0][0]
    acc = U.zero()
    for i in range(k):
        if U.is_zero(M[i][0]):
            continue
        sub = [row[1:] for t, row in enumerate(M) if t != i]
        t = U.mul(M[i][0], _det_trunc(sub, U))
        acc = acc + t if i % 2 == 0 else acc - t
    return acc


def stratum_equations(reduction: Any, S_u: Sequence[Sequence[Any]], r: int, k: int, atol: float = 0.0) -> list:
    """Equations of ``L_k`` in ``u`` besides ``g``: the non-zero ``(k - r)``-minors of ``S(x(u))``."""
    p = k - r
    if p <= 0 or not S_u or p > min(len(S_u), len(S_u[0])):
        return []
    return minors_in_u(reduction, S_u, p, atol, composed=True)


# --------------------------------------------------------------------------
# rank strata
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class StrataResult:
    """Rank strata of ``V`` at ``q0`` (docs/json.md: analyze ``rank_strata`` and ``singularity.kinematic``).

    Attributes
    ----------
    strata : list of (int, int)
        ``(k, real local dimension of L_k at q0)`` for ``r < k <= d_max``.
    kinematic : bool or None
        ``V`` near ``q0`` is not contained in ``L_{r+1}`` (``None``: undecided, see module docstring).
    equations : dict
        ``{"schur": {k: (k-r)-minors of S}, "seed": {k: C(6 gamma, k) C(n, k)},
        "rows_reduced": sum_l dim A_l}`` - how many equations each formulation needs.
    cones : dict
        ``k -> StratumCone`` of ``L_k`` (``C^K L_k`` and the sequence ``(i, dim K^{k,i})``, eq. Kki).
    rank, max_rank, order : int
    tol : float
    notes : list of str
    """

    strata: list
    kinematic: bool | None
    equations: dict
    cones: dict
    rank: int
    max_rank: int
    order: int
    tol: float
    notes: list = field(default_factory=list)
    germs: dict = field(default_factory=dict, repr=False)


def rank_strata(mechanism: Mechanism, reduction: Any, *, tol: "float | Tolerances | None" = None,
                max_rank: int | None = None) -> StrataResult:
    """Real local dimension at ``q0`` of every ``L_k``, ``r < k <= d_max``, and the kinematic decision.

    Parameters
    ----------
    mechanism : Mechanism
    reduction : pinlocal.local.Reduction
        At the configuration and order to use (``x(u)``, ``g``).
    tol : float or Tolerances, optional
        Floating tolerances (default: the reduction's ``tolerances``).
    max_rank : int, optional
        ``d_max`` if already known (default: :func:`pinlocal.analysis.max_rank`).

    Returns
    -------
    StrataResult

    Examples
    --------
    >>> import pinlocal
    >>> from pinlocal.local import reduce
    >>> m = pinlocal.load(pinlocal.model_path("double_watt"))
    >>> s = rank_strata(m, reduce(m, 4))
    >>> s.strata, s.kinematic, s.equations["schur"], s.equations["seed"]
    ([(9, 0)], True, {9: 2}, {9: 486200})
    """
    from .local import reduce
    mech = reduction.mechanism
    tols = reduction.tolerances if tol is None else Tolerances.coerce(tol)
    tol = tols.rank
    r, d, K = reduction.rank, reduction.d, reduction.order
    if max_rank is None:
        max_rank = max(_max_rank(mech, tol=tol), r)
    notes: list[str] = []
    equations: dict = {"schur": {}, "seed": {}, "rows_reduced": None}
    if r >= max_rank:
        return StrataResult([], False, equations, {}, r, max_rank, K, tol,
                            ["rank J(q0) = d_max: the rank is locally constant (lower semicontinuity)"])
    last: Exception | None = None
    for extra in range(0, 5):
        if extra:
            reduction = reduce(mech, K + extra, q=reduction.q, tol=tols, previous=reduction)
        try:
            out = _strata_at(reduction, mech, r, d, max_rank, tols, equations, notes)
        except UnsupportedError as exc:      # a germ not determined at this order: raise the order
            last = exc
            continue
        if extra:
            notes.append(f"germs of the strata determined at order {reduction.order} (asked: {K})")
        return out
    raise last if last else UnsupportedError("rank strata not determined")


def _strata_at(reduction: Any, mech: Mechanism, r: int, d: int, max_rank: int, tols: Tolerances,
               equations: dict, notes: list) -> "StrataResult":
    """Germs of ``V`` and of every ``L_k`` at one order (module docstring, 3); raises UnsupportedError."""
    from .local import germ
    K = reduction.order
    tol = tols.rank
    atol = 0.0
    if not reduction.exact:
        s0 = float(np.max(np.abs(reduction.jacobian))) if reduction.jacobian.size else 1.0
        atol = tols.zero * max(s0, 1.0)
    S_u, S_rows, S_cols, rS = schur_in_u(reduction, tol, atol)
    if rS != r:
        raise UnsupportedError(f"{mech.source or mech.name}: rank of J(q0) ambiguous at tolerance {tol:g} "
                               f"({rS} vs {r})")
    equations["rows_reduced"] = len(S_rows) + r
    gV = germ(reduction.g, d, K, reduction.exact, tols)
    strata, cones, germs = [], {}, {"V": gV}
    for k in range(r + 1, max_rank + 1):
        eqs = stratum_equations(reduction, S_u, r, k, atol)
        equations["schur"][k] = comb(len(S_rows), k - r) * comb(len(S_cols), k - r)
        equations["seed"][k] = seed_minor_count(mech, k)
        gL = germ(list(reduction.g) + list(eqs), d, K, reduction.exact, tols)
        strata.append((k, int(gL.local_dimension)))
        germs[k] = gL
        cones[k] = stratum_cone(reduction, gL, _linear_rank(list(reduction.g) + list(eqs), d,
                                                            reduction.exact, tol))
    kinematic = _kinematic(reduction, gV, germs[r + 1], stratum_equations(reduction, S_u, r, r + 1, atol), notes)
    return StrataResult(strata, kinematic, equations, cones, r, max_rank, K, tol, notes, germs)


@dataclass(frozen=True)
class StratumCone:
    """``C^K L_k`` through ``K^{k,1} ⊇ K^{k,2} ⊇ ...`` (seed eqs. CqR, Kki).

    Attributes
    ----------
    order : int
        ``kappa``: the sequence is constant from here on (to the available order).
    dimension : int
        ``dim C^K L_k`` (0: no smooth arc of rank ``< k`` through ``q0``).
    sequence : list of (int, int)
        ``(i, dim K^{k,i})``.
    lines : list of ndarray (n,)
        Unit directions in joint space of the lines of ``C^K L_k`` found with infinite contact.
    """

    order: int
    dimension: int
    sequence: list
    lines: list


def _linear_rank(eqs: Sequence[Any], d: int, exact: bool, tol: float) -> int:
    """Rank of the linear parts of power series in ``u`` (they cut ``K^{k,1}`` out of ``ker J``)."""
    from .local import poly_dict
    rows = []
    for p in eqs:
        dct = poly_dict(p, d)
        rows.append([dct.get(tuple(1 if t == i else 0 for t in range(d)), 0) for i in range(d)])
    if not rows or d == 0:
        return 0
    if exact:
        return exact_rank(rows)
    return numerical_rank(np.array(rows, dtype=float), tol)


def stratum_cone(reduction: Any, gL: Any, rho: int) -> StratumCone:
    """Assemble ``C^K L_k`` from the germ of ``L_k`` in ``u`` (module docstring, 3).

    ``rho`` is the rank of the linear parts of the equations: ``K^{k,1}`` has dimension
    ``d - rho``; the higher cones are those of the germ on the manifold the linear parts cut
    out (contact orders of arcs, as in :mod:`pinlocal.cones`).
    """
    d2 = reduction.d - rho
    if d2 <= 0:
        return StratumCone(1, 0, [(1, 0)], [])
    if gL.min_order is None:
        return StratumCone(1, d2, [(1, d2)], [])
    if gL.sequence is not None:
        return StratumCone(gL.cone_order, gL.cone_dimension, list(gL.sequence), [])
    m = gL.min_order
    seq = []
    for i in range(1, max(gL.cone_order, 1) + 1):
        if i < m:
            seq.append((i, d2))
        else:
            seq.append((i, 1 if any(ln.contact is None or ln.contact >= i + 1 for ln in gL.cone_lines) else 0))
    lines = []
    for ln in gL.cone_lines:
        if ln.contact is None:
            v = reduction.kernel @ ln.direction
            lines.append(v / np.linalg.norm(v))
    return StratumCone(max(gL.cone_order, 1), gL.cone_dimension, seq, lines)


def _kinematic(reduction: Any, gV: Any, gL: Any, eqs_L: list, notes: list) -> bool | None:
    """Is ``V`` near ``q0`` not contained in ``L_{r+1}``? (module docstring)"""
    if gV.local_dimension == 0:
        return False                     # V = {q0}: the differential DOF is constant on it
    if gL.local_dimension < gV.local_dimension:
        return True
    if gV.local_dimension == 1:
        nv, nl = len(gV.half_branches), len(gL.half_branches)
        if nl >= nv:
            return False
        notes.append(f"{nv - nl} of the {nv} half-branches of V leave L_{reduction.rank + 1}")
        return True
    if not reduction.g:
        # V is the smooth image of x(u): contained iff the Schur entries vanish on it
        return bool(eqs_L)
    notes.append("kinematic: V and L_{r+1} have the same dimension >= 2; containment not decided")
    return None


# --------------------------------------------------------------------------
# the seed's literal formulation (eq. Lknu)
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class LkSystem:
    """``L_{k, q0}^nu`` (seed eq. Lknu) in ``x1..xn`` with all structurally non-zero ``k``-minors.

    Attributes
    ----------
    equations : list
        The entries of ``T_1 + ... + T_nu`` of every loop (eq. Vk) and
        ``sum_{j <= nu} d^j m / j!`` of every formed minor (eq. dm), polynomials in ``x``.
    local_dimension : int
        Real local dimension at 0 (:func:`pinlocal.local.germ` with ``d = n``).
    germ : Germ
    formed, seed_count : int
    """

    k: int
    order: int
    equations: list
    local_dimension: int
    germ: Any
    formed: int
    seed_count: int


def lk_system(mechanism: Mechanism, k: int, order: int, *, tol: float | None = None) -> LkSystem:
    """Build eq. Lknu literally and find its real local dimension at 0 (small cases; cross-check)."""
    from .expansion import expand
    from .local import germ
    mech = mechanism.substituted() if mechanism.parameters else mechanism
    res = minor_differentials(mech, k, order, tol=tol)
    ops = res.series.ops
    e = expand(mech, order)
    eqs = []
    for l, loop in enumerate(mech.loops):
        P = e.partial_sum(l, order)
        for row in P:
            for c in row:
                if e.exact:
                    if not c.is_zero():
                        eqs.append(c)
                else:
                    eqs.append(c.embed(loop.joints, mech.n))
    for m in res.minors:
        acc = ops.zero()
        for nu in range(1, order + 1):
            f = flint.fmpq(1, factorial(nu)) if res.exact else 1.0 / factorial(nu)
            acc = acc + ops.scale(m.differentials[nu], f)
        if not ops.is_zero(acc, res.zero_atol.get(1, 0.0)):
            eqs.append(acc)
    g = germ(eqs, mech.n, order, res.exact, tol)
    return LkSystem(k=k, order=order, equations=eqs, local_dimension=int(g.local_dimension), germ=g,
                    formed=res.formed, seed_count=res.seed_count)
