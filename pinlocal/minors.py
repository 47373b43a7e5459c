"""Differentials of the Jacobian minors (seed eqs. dm, dmdt), without enumerating all minors.

The ``alpha beta``-minor of order ``k`` of the ``6 gamma x n`` constraint Jacobian
``J`` (seed eq. J) is ``m(q) = det J_{alpha beta}(q)``; its differentials at
``q0`` are ``d^nu m(x) = d^nu/dt^nu m(q0 + t x)|_{t=0}``, homogeneous of degree
``nu`` in ``x``.  The columns of ``J_l`` are the signed screws ``s_j S_j`` of the
joints of loop ``l`` (zero for joints outside the loop), whose differentials
``d^a S_j`` come from the engine (:func:`pinlocal.expansion.expand`, eq. dSk).

Coefficient of eq. dm.  By multilinearity of the determinant in its columns
(Leibniz rule),

    d^nu det(c_1, ..., c_k) = sum_{a_1 + ... + a_k = nu} nu!/(a_1! ... a_k!) det(d^{a_1} c_1, ..., d^{a_k} c_k).

The seed prints the coefficient ``nu!/(a_k! n_1! ... n_nu!)`` with ``n_i`` the
number of ``a_j`` equal to ``i``.  The extra ``1/(n_1! ... n_nu!)`` is a slip:
it changes every term in which two columns carry derivatives of the same
degree (e.g. ``a = (1, 1)`` for ``nu = 2``), and brute force (the determinant of
``J(q0 + t x)``, tests/test_minors.py) agrees with the Leibniz coefficient only.
On the seed's 4-bar the two coincide (the terms that differ vanish there),
which is why its printed lists are reproduced either way.  ``coefficient="seed"``
evaluates the printed formula for comparison.

The seed's 4-bar lists ("Analysis of L_i"), with the mirrored screws (omega first, as in the README): they are the
3-minors (the text says "2-minors") of the three rows ``w_z, v_x, v_y`` that are not identically
zero, one per column triple.  ``d m`` matches exactly and in the printed order (column triples
123, 124, 134, 234); ``d^3 m`` matches exactly as a set, the printed list giving the last two
(triples 134 and 234) in the other order; ``d^2 m = 0``.  Tests: tests/test_minors.py.

Structural zeros (never formed).  For loop ``l`` every column of ``J_l(q)`` and
every differential of it lies in the screw algebra ``A_l`` of the loop (the
Lie closure of its joint screws; ``Ad_{exp}`` preserves it).  Hence a minor
vanishes identically when

* its rows of loop ``l`` are dependent on ``A_l`` (rank of ``A_l`` restricted to
  those coordinate rows below their number; this covers coordinate rows
  outside the span, e.g. 3 of the 6 rows of a planar loop, and more than
  ``dim A_l`` rows), or
* the pattern of structurally non-zero entries (row of loop ``l``, column of a
  joint of loop ``l``) admits no perfect matching (block structure by loops).

Evaluation.  For a surviving minor the constant block ``C = J_{alpha beta}(q0)``
is brought to ``U C W = diag(sigma_1..sigma_rho, 0, ..., 0)`` by invertible
constant row and column operations (exact elimination, or an SVD in floats);
eq. dm is multilinear, so it applies verbatim to the transformed columns
``c'_j = U sum_i W_ij c_i`` with ``d^a c'_j = U sum_i W_ij d^a c_i``, and
``d^nu m = d^nu det(U J W) / (det U det W)``.  In that basis a term of eq. dm
survives only when every column ``j > rho`` is differentiated, and its
determinant reduces to ``prod_{a_j = 0} sigma_j`` times the principal
``p x p`` determinant of the differentiated columns, ``p <= nu``.
With symbolic parameters in the constant block the terms are evaluated directly.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations
from math import comb, factorial, prod
from typing import Any, Iterator, Sequence

import flint
import numpy as np

from .errors import ModelError, UnsupportedError
from .expansion import expand
from .linalg import exact_rank, numerical_rank
from .mechanism import Mechanism
from .rings import FPoly, to_fmpq
from .rings.ops import PolyOps
from .screws import lie_closure
from .tolerances import DEFAULT_TOL

__all__ = ["JacobianSeries", "jacobian_series", "Structure", "structure", "MinorsResult", "Minor",
           "minor_differentials", "compositions", "seed_minor_count",
           "det_c", "DEFAULT_TOL", "MAX_FORMED"]

"""Default relative tolerance of zero decisions in floating mode."""

MAX_FORMED = 200_000
"""Refuse (UnsupportedError) to form more structurally non-zero minors than this."""


def det_c(M: Sequence[Sequence[Any]], zero: Any, is_zero=None) -> Any:
    """Determinant of a square matrix over any commutative ring, division free.

    Dynamic programme over the columns (``O(2^k k)`` products): ``D[S]`` is the
    minor of the rows ``S`` and the first ``|S|`` columns.  Entries for which
    ``is_zero`` holds are skipped.

    >>> det_c([[1, 2], [3, 4]], 0)
    -2
    """
    k = len(M)
    if k == 0:
        return zero + 1
    skip = is_zero or (lambda e: e == 0)
    D: dict[int, Any] = {0: zero + 1}
    for col in range(k):
        nxt: dict[int, Any] = {}
        for S, val in D.items():
            # the new row i goes to position |S|: sign = (-1)^(number of rows in S above i)
            for i in range(k):
                if S >> i & 1:
                    continue
                e = M[i][col]
                if skip(e):
                    continue
                above = bin(S >> (i + 1)).count("1")
                t = val * e
                key = S | (1 << i)
                if above % 2:
                    nxt[key] = nxt[key] - t if key in nxt else -t
                else:
                    nxt[key] = nxt[key] + t if key in nxt else t
        D = nxt
        if not D:
            return zero
    return D.get((1 << k) - 1, zero)


def compositions(nu: int, k: int) -> Iterator[tuple[int, ...]]:
    """All ``(a_1..a_k)`` of non-negative integers with sum ``nu`` (the multi-indices of eq. dm).

    >>> list(compositions(2, 2))
    [(0, 2), (1, 1), (2, 0)]
    """
    if k == 0:
        if nu == 0:
            yield ()
        return
    if k == 1:
        yield (nu,)
        return
    for a in range(nu + 1):
        for rest in compositions(nu - a, k - 1):
            yield (a,) + rest


def _positive_compositions(nu: int, p: int) -> Iterator[tuple[int, ...]]:
    for c in compositions(nu - p, p):
        yield tuple(a + 1 for a in c)


def leibniz_coefficient(a: Sequence[int]) -> int:
    """``nu! / (a_1! ... a_k!)``: the true coefficient of eq. dm (multinomial Leibniz rule)."""
    return factorial(sum(a)) // prod(factorial(x) for x in a)


def seed_coefficient(a: Sequence[int]) -> Any:
    """The coefficient as printed in the seed's eq. dm: ``nu! / (a_k! n_1! ... n_nu!)``."""
    import sympy as sp
    nu = sum(a)
    counts = [sum(1 for x in a if x == i) for i in range(1, nu + 1)]
    return sp.Rational(factorial(nu), prod(factorial(x) for x in a) * prod(factorial(c) for c in counts))


def seed_minor_count(mechanism: Mechanism, k: int) -> int:
    """``C(6 gamma, k) C(n, k)``: the number of ``k``-minors in the seed's eq. Lk."""
    return comb(6 * mechanism.gamma, k) * comb(mechanism.n, k)


# --------------------------------------------------------------------------
# the Jacobian series
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class JacobianSeries:
    """Differentials ``d^a J`` of the constraint Jacobian at ``q0`` (from the engine, eq. dSk).

    Attributes
    ----------
    mechanism : Mechanism
        As used (parameters kept symbolic in exact mode, substituted in floating mode).
    order : int
        Highest ``a``.
    exact : bool
    terms : tuple
        ``terms[a][row][col]``: ``d^a J`` entry, a ring element in the global joint
        variables (``fmpq_mpoly`` in ``x1..xn`` then parameters, or ``FPoly`` in ``n``
        variables), homogeneous of degree ``a``; ``a = 0`` is ``J(q0)``.
        ``J(q0 + x) = sum_a terms[a](x) / a!``.
    ops : pinlocal.rings.ops.PolyOps
    parameters : tuple of str
        Symbolic parameters of the exact ring (empty in floating mode).
    """

    mechanism: Mechanism
    order: int
    exact: bool
    terms: tuple
    ops: Any
    parameters: tuple = ()

    @property
    def shape(self) -> tuple[int, int]:
        return 6 * self.mechanism.gamma, self.mechanism.n

    def constant_matrix(self) -> list[list]:
        """``J(q0)`` as numbers (fmpq or float); raises if it involves parameters."""
        out = []
        for row in self.terms[0]:
            r = [self.ops.constant_value(e) for e in row]
            if any(v is None for v in r):
                raise UnsupportedError(f"{self.mechanism.source or self.mechanism.name}: "
                                       "J(q0) involves symbolic parameters; substitute them (--set)")
            out.append(r)
        return out

    def taylor(self, degree: int) -> list[list]:
        """``J(q0 + x)`` truncated after ``degree``: ``sum_{a <= degree} d^a J / a!``."""
        m, n = self.shape
        ops = self.ops
        out = [[ops.zero() for _ in range(n)] for _ in range(m)]
        for a in range(min(degree, self.order) + 1):
            f = flint.fmpq(1, factorial(a)) if self.exact else 1.0 / factorial(a)
            for i in range(m):
                for j in range(n):
                    e = self.terms[a][i][j]
                    if not ops.is_zero(e):
                        out[i][j] = out[i][j] + ops.scale(e, f)
        return out


def jacobian_series(mechanism: Mechanism, order: int, *, q: Sequence[float] | None = None,
                    exact: bool | None = None) -> JacobianSeries:
    """``d^a J`` at ``q0`` for ``a = 0..order`` from the engine's ``d^a S`` (eq. dSk).

    Column ``j`` of ``J_l`` is the signed screw of joint ``j`` in loop ``l``
    (``LoopSeries.dS[a][i]`` at the joint's loop position ``i``), zero when ``j``
    is not in loop ``l``.

    Examples
    --------
    >>> import pinlocal
    >>> js = jacobian_series(pinlocal.load(pinlocal.model_path("four_bar")), 1)
    >>> [str(js.terms[0][4][j]) for j in range(4)]     # v_y row of J(q0)
    ['-L', '-2*L', '-L', '0']
    """
    e = expand(mechanism, order, q=q, exact=exact, screw_order=order)
    mech = e.mechanism
    n, gamma = mech.n, mech.gamma
    if e.exact:
        ring = e.ring
        ops = PolyOps(True, n, ring.ctx, len(ring.parameters))
        params = tuple(ring.parameters)
    else:
        ops = PolyOps(False, n)
        params = ()
    terms = []
    for a in range(order + 1):
        M = [[ops.zero() for _ in range(n)] for _ in range(6 * gamma)]
        for l, loop in enumerate(e.loops):
            for i, j in enumerate(loop.joints):
                col = loop.dS[a][i]
                for c in range(6):
                    v = col[c]
                    if not e.exact:
                        v = v.embed(loop.joints, n) if isinstance(v, FPoly) else FPoly.constant(n, float(v))
                    M[6 * l + c][j] = M[6 * l + c][j] + v
        terms.append(tuple(tuple(r) for r in M))
    if not e.exact and mech.parameters:
        mech = mech.substituted()
    return JacobianSeries(mechanism=mech, order=order, exact=e.exact, terms=tuple(terms), ops=ops,
                          parameters=params)


# --------------------------------------------------------------------------
# structural zeros
# --------------------------------------------------------------------------

def _rank_exact(M: Any) -> int:
    """Exact rank; through flint when the entries are rational (fast), else sympy (parameters)."""
    if M.shape[0] == 0 or M.shape[1] == 0:
        return 0
    if all(e.is_Rational for e in M):
        return exact_rank([[flint.fmpq(int(e.p), int(e.q)) for e in M.row(i)] for i in range(M.shape[0])])
    return M.rank(simplify=True)


def _lie_closure_basis(Y: Any, exact: bool, tol: float):
    """Basis (columns) of the Lie algebra generated by the columns of ``Y`` (6 x m), by :func:`lie_closure`.

    Exact ``Y`` is a sympy Matrix (symbolic parameters); rational loops go through
    :func:`_rational_loop_basis` instead.
    """
    cols = [list(Y[:, i]) for i in range(Y.shape[1])]
    if exact:
        import sympy as sp
        basis = lie_closure([[sp.expand(e) for e in c] for c in cols],
                            lambda vs: _rank_exact(sp.Matrix(vs).T) if vs else 0)
        return sp.Matrix(basis).T if basis else sp.Matrix.zeros(6, 0)
    scale = max(1.0, float(np.max(np.abs(Y)))) if Y.size else 1.0

    def rank(vs):
        if not vs:
            return 0
        return numerical_rank(np.array(vs, dtype=float), tol, floor=scale)
    basis = lie_closure(cols, rank)
    return np.array(basis, dtype=float).T if basis else np.zeros((6, 0))


def _rational_loop_basis(screws: Sequence[Sequence[Any]]) -> list[list]:
    """Basis of the screw algebra of rational screws as ``fmpq`` 6-lists (brackets and ranks in flint)."""
    cols = [[to_fmpq(e) for e in z] for z in screws]
    return lie_closure(cols, lambda vs: exact_rank(vs) if vs else 0)


@dataclass(frozen=True)
class Structure:
    """Which minors can be non-zero, from the loops' screw algebras and the loop/column pattern.

    Attributes
    ----------
    algebra_dims : tuple of int
        ``dim A_l`` per loop.
    row_sets : tuple of dict
        ``row_sets[l][c]``: the admissible sets of ``c`` global rows of loop ``l``
        (coordinate rows on which ``A_l`` projects onto ``R^c``).
    loop_columns : tuple of frozenset
        Joints (columns) of each loop.
    """

    algebra_dims: tuple[int, ...]
    row_sets: tuple
    loop_columns: tuple


def structure(mechanism: Mechanism, *, exact: bool | None = None, tol: float | None = None) -> Structure:
    """Screw algebras of the loops and the admissible row sets per loop (see module docstring)."""
    tol = DEFAULT_TOL if tol is None else tol
    exact = mechanism.exact if exact is None else exact
    dims, row_sets, loop_cols = [], [], []
    rational = exact and not mechanism.parameters
    for l, loop in enumerate(mechanism.loops):
        if rational:
            basis = _rational_loop_basis(mechanism.loop_reference_screws(l))
            d = len(basis)
        elif exact:
            import sympy as sp
            Y = sp.Matrix([list(z) for z in mechanism.loop_reference_screws(l)]).T
            B = _lie_closure_basis(Y, True, tol)
            d = B.shape[1]
        else:
            Y = mechanism.loop_screw_array(l).T
            B = _lie_closure_basis(Y, False, tol)
            d = B.shape[1]
        sets: dict[int, list[tuple[int, ...]]] = {0: [()]}
        for c in range(1, d + 1):
            ok = []
            for rows in combinations(range(6), c):
                if rational:
                    rk = exact_rank([[b[r] for b in basis] for r in rows])
                elif exact:
                    rk = _rank_exact(B.extract(list(rows), list(range(d))))
                else:
                    rk = numerical_rank(B[list(rows), :], tol, reference=max(1.0, float(np.max(np.abs(B)))))
                if rk == c:
                    ok.append(tuple(6 * l + r for r in rows))
            if not ok:
                break
            sets[c] = ok
        dims.append(d)
        row_sets.append(sets)
        loop_cols.append(frozenset(loop.joints))
    return Structure(algebra_dims=tuple(dims), row_sets=tuple(row_sets), loop_columns=tuple(loop_cols))


def _has_matching(counts: Sequence[int], loop_cols: Sequence[frozenset], cols: Sequence[int]) -> bool:
    """Perfect matching between ``counts[l]`` row slots of each loop and the columns ``cols``."""
    slots = [l for l, c in enumerate(counts) for _ in range(c)]
    if len(slots) != len(cols):
        return False
    match: dict[int, int] = {}           # column -> slot

    def augment(s: int, seen: set) -> bool:
        l = slots[s]
        for c in cols:
            if c in loop_cols[l] and c not in seen:
                seen.add(c)
                if c not in match or augment(match[c], seen):
                    match[c] = s
                    return True
        return False

    return all(augment(s, set()) for s in range(len(slots)))


def _row_count_vectors(st: Structure, k: int) -> Iterator[tuple[int, ...]]:
    caps = [max(s) for s in st.row_sets]

    def rec(l: int, left: int) -> Iterator[tuple[int, ...]]:
        if l == len(caps):
            if left == 0:
                yield ()
            return
        for c in range(min(caps[l], left) + 1):
            for rest in rec(l + 1, left - c):
                yield (c,) + rest
    yield from rec(0, k)


def candidate_minors(st: Structure, k: int, n: int, limit: int = MAX_FORMED
                     ) -> Iterator[tuple[tuple[int, ...], tuple[int, ...]]]:
    """The ``(rows, columns)`` of every ``k``-minor not structurally zero, in lexicographic order.

    Raises :class:`UnsupportedError` after ``limit`` of them.
    """
    # upper bound of the work first: refuse before enumerating millions of column sets
    bound = 0
    for counts in _row_count_vectors(st, k):
        active = [l for l, c in enumerate(counts) if c]
        usable = set().union(*[st.loop_columns[l] for l in active]) if active else set()
        bound += comb(len(usable), k) * prod(len(st.row_sets[l][c]) for l, c in enumerate(counts))
        if bound > limit:
            raise UnsupportedError(
                f"the {k}-minors that are not structurally zero are too many to form (more than "
                f"{limit} candidates); the local analysis (pinlocal analyze, Schur formulation) "
                "answers without them")
    found = 0
    out = []
    for counts in _row_count_vectors(st, k):
        active = [l for l, c in enumerate(counts) if c]
        usable = sorted(set().union(*[st.loop_columns[l] for l in active])) if active else []
        colsets = [cols for cols in combinations(usable, k) if _has_matching(counts, st.loop_columns, cols)]
        if not colsets:
            continue
        per_loop = [st.row_sets[l][c] for l, c in enumerate(counts)]
        for rowparts in _product(per_loop):
            rows = tuple(sorted(r for part in rowparts for r in part))
            for cols in colsets:
                found += 1
                if found > limit:
                    raise UnsupportedError(
                        f"more than {limit} structurally non-zero {k}-minors; the local analysis "
                        "(pinlocal analyze, Schur formulation) answers without them")
                out.append((rows, cols))
    out.sort()
    yield from out


def _product(lists: Sequence[Sequence[Any]]) -> Iterator[tuple]:
    if not lists:
        yield ()
        return
    for a in lists[0]:
        for rest in _product(lists[1:]):
            yield (a,) + rest


# --------------------------------------------------------------------------
# eq. dm
# --------------------------------------------------------------------------

def _adapted_bases(C: list[list], exact: bool, tol_abs: float):
    """Invertible ``U, W`` with ``U C W = diag(sigma_1..sigma_rho, 0..0)``; also ``det U det W``.

    Exact: Gaussian elimination with full pivoting (``sigma = 1``).  Floats: SVD,
    singular values ``<= tol_abs`` are set to zero (the explicit rank decision).
    """
    k = len(C)
    if not exact:
        A = np.array(C, dtype=float).reshape(k, k)
        P, s, Qt = np.linalg.svd(A)
        rho = numerical_rank(None, tol_abs, reference=1.0, s=s)
        U, W = P.T, Qt.T
        detUW = float(np.linalg.det(U) * np.linalg.det(W))
        return U.tolist(), W.tolist(), [float(v) for v in s[:rho]], detUW
    A = [[flint.fmpq(v) for v in row] for row in C]
    U = [[flint.fmpq(int(i == j)) for j in range(k)] for i in range(k)]
    W = [[flint.fmpq(int(i == j)) for j in range(k)] for i in range(k)]
    rho = 0
    for t in range(k):
        piv = next(((i, j) for i in range(t, k) for j in range(t, k) if A[i][j] != 0), None)
        if piv is None:
            break
        i, j = piv
        A[t], A[i] = A[i], A[t]
        U[t], U[i] = U[i], U[t]
        for row in A:
            row[t], row[j] = row[j], row[t]
        for row in W:
            row[t], row[j] = row[j], row[t]
        p = A[t][t]
        inv = 1 / p
        A[t] = [v * inv for v in A[t]]
        U[t] = [v * inv for v in U[t]]
        for i2 in range(k):
            if i2 != t and A[i2][t] != 0:
                f = A[i2][t]
                A[i2] = [a - f * b for a, b in zip(A[i2], A[t])]
                U[i2] = [a - f * b for a, b in zip(U[i2], U[t])]
        # clear row t to the right by column operations
        for j2 in range(t + 1, k):
            f = A[t][j2]
            if f != 0:
                for r in range(k):
                    A[r][j2] -= f * A[r][t]
                    W[r][j2] -= f * W[r][t]
        rho += 1
    detUW = flint.fmpq_mat(U).det() * flint.fmpq_mat(W).det()
    return U, W, [flint.fmpq(1)] * rho, detUW


def _transform_column(ops: PolyOps, Da: list[list], U: list[list], W: list[list], j: int) -> list:
    """``U (D_a W)[:, j]`` for a k x k polynomial matrix ``D_a``."""
    k = len(Da)
    col = [ops.zero() for _ in range(k)]
    for i in range(k):
        w = W[i][j]
        if w == 0:
            continue
        for r in range(k):
            e = Da[r][i]
            if not ops.is_zero(e):
                col[r] = col[r] + ops.scale(e, w)
    out = []
    for r in range(k):
        acc = ops.zero()
        for s in range(k):
            u = U[r][s]
            if u != 0 and not ops.is_zero(col[s]):
                acc = acc + ops.scale(col[s], u)
        out.append(acc)
    return out


def _minor_blocks(js: JacobianSeries, rows: Sequence[int], cols: Sequence[int]) -> list[list[list]]:
    return [[[js.terms[a][r][c] for c in cols] for r in rows] for a in range(js.order + 1)]


def _dm_adapted(js: JacobianSeries, blocks: list[list[list]], C: list[list], order: int,
                tol_abs: float, coefficient: str) -> dict[int, Any]:
    """``d^nu m`` for ``nu = 1..order`` by eq. dm in adapted bases (module docstring)."""
    ops = js.ops
    k = len(C)
    U, W, sigma, detUW = _adapted_bases(C, js.exact, tol_abs)
    rho = len(sigma)
    tail = list(range(rho, k))
    cache: dict[tuple[int, int], list] = {}

    def dcol(a: int, j: int) -> list:
        if (a, j) not in cache:
            cache[(a, j)] = _transform_column(ops, blocks[a], U, W, j)
        return cache[(a, j)]

    is_zero = (lambda e: ops.is_zero(e)) if js.exact else (lambda e: not e.c)
    out = {}
    for nu in range(1, order + 1):
        acc = ops.zero()
        s = len(tail)
        for extra in range(0, max(-1, nu - s) + 1):
            for head in combinations(range(rho), extra):
                T = sorted(head + tuple(tail))
                p = len(T)
                if p == 0 or p > nu:
                    continue
                const = prod((sigma[j] for j in range(rho) if j not in head), start=flint.fmpq(1)
                             if js.exact else 1.0)
                for a in _positive_compositions(nu, p):
                    coef = leibniz_coefficient(a) if coefficient == "leibniz" else seed_coefficient(a)
                    if coefficient != "leibniz":
                        coef = flint.fmpq(int(coef.p), int(coef.q)) if js.exact else float(coef)
                    M = [[dcol(a[jj], j)[i] for jj, j in enumerate(T)] for i in T]
                    d = det_c(M, ops.zero(), is_zero)
                    if not is_zero(d):
                        acc = acc + ops.scale(d, const * coef)
        out[nu] = ops.scale(acc, 1 / detUW) if js.exact else acc * (1.0 / detUW)
    return out


def _dm_direct(js: JacobianSeries, blocks: list[list[list]], order: int, coefficient: str) -> dict[int, Any]:
    """``d^nu m`` by eq. dm term by term (used when ``J(q0)`` involves parameters)."""
    ops = js.ops
    k = len(blocks[0])
    out = {}
    for nu in range(1, order + 1):
        acc = ops.zero()
        for a in compositions(nu, k):
            M = [[blocks[a[j]][i][j] for j in range(k)] for i in range(k)]
            d = det_c(M, ops.zero(), ops.is_zero)
            if ops.is_zero(d):
                continue
            if coefficient == "leibniz":
                coef = leibniz_coefficient(a)
            else:
                c = seed_coefficient(a)
                coef = flint.fmpq(int(c.p), int(c.q)) if js.exact else float(c)
            acc = acc + ops.scale(d, coef)
        out[nu] = acc
    return out


@dataclass(frozen=True)
class Minor:
    """One structurally non-zero minor: global rows, columns (0-based) and its differentials."""

    rows: tuple[int, ...]
    cols: tuple[int, ...]
    differentials: dict = field(default_factory=dict)   # nu -> ring element (d^nu m, not divided by nu!)


@dataclass(frozen=True)
class MinorsResult:
    """Differentials of the ``k``-minors of ``J`` at ``q0`` (seed eq. dm), docs/json.md: minors.

    Attributes
    ----------
    k, order : int
    exact : bool
    tol : float or None
        Relative zero tolerance (floating mode only).
    seed_count : int
        ``C(6 gamma, k) C(n, k)`` (the seed's count).
    formed : int
        Minors actually formed (not structurally zero).
    minors : tuple of Minor
    series : JacobianSeries
    """

    k: int
    order: int
    exact: bool
    tol: float | None
    seed_count: int
    formed: int
    minors: tuple
    series: JacobianSeries
    zero_atol: dict = field(default_factory=dict)

    def nonzero(self, nu: int) -> list[Minor]:
        """Minors whose ``d^nu m`` is not the zero polynomial."""
        ops = self.series.ops
        return [m for m in self.minors if not ops.is_zero(m.differentials[nu], self.zero_atol.get(nu, 0.0))]


def minor_differentials(mechanism: Mechanism, k: int, order: int, *, q: Sequence[float] | None = None,
                        tol: float | None = None, exact: bool | None = None,
                        coefficient: str = "leibniz", limit: int = MAX_FORMED) -> MinorsResult:
    """``d^nu m_{alpha beta}`` (seed eq. dm) at ``q0`` of all ``k``-minors of ``J``, ``nu = 1..order``.

    Structurally zero minors (module docstring) are never formed.

    Parameters
    ----------
    mechanism : Mechanism
    k : int
        Minor size, ``1 <= k``.
    order : int
        Highest differential ``N``.
    q : array_like of shape (n,), optional
        Configuration (default ``q0``).
    tol : float, optional
        Relative tolerance of zero decisions in floating mode (default 1e-9):
        a polynomial is zero when its coefficients are below
        ``tol * nu! * c^k``, ``c`` the largest coefficient of ``d^a J / a!``, ``a <= N``.
    coefficient : {"leibniz", "seed"}
        The true multinomial coefficient, or the seed's printed one (for comparison).

    Returns
    -------
    MinorsResult

    Examples
    --------
    The seed's 4-bar (mirrored screws, omega first): first differentials of the 3-minors.

    >>> import pinlocal
    >>> r = minor_differentials(pinlocal.load(pinlocal.model_path("four_bar")), 3, 1)
    >>> [str(r.series.ops.degree_part(m.differentials[1], 1)) for m in r.nonzero(1)]
    ['-x2*L^2', '-2*x2*L^2 - x3*L^2', '-x2*L^2', 'x3*L^2']
    """
    if k < 1 or order < 1:
        raise ModelError(f"{mechanism.source or mechanism.name}: --k and --order must be >= 1")
    if coefficient not in ("leibniz", "seed"):
        raise ValueError("coefficient must be 'leibniz' or 'seed'")
    js = jacobian_series(mechanism, order, q=q, exact=exact)
    mech = js.mechanism
    tol_rel = None if js.exact else (DEFAULT_TOL if tol is None else tol)
    st = structure(mech, exact=js.exact, tol=tol_rel or DEFAULT_TOL)
    ops = js.ops
    cmax = 0.0
    zero_atol: dict[int, float] = {}
    if not js.exact:
        cmax = max(ops.max_abs(e) / factorial(a) for a in range(order + 1) for row in js.terms[a] for e in row)
        cmax = max(cmax, 1e-300)
        zero_atol = {nu: tol_rel * factorial(nu) * cmax ** k for nu in range(1, order + 1)}
    from .progress import progress
    out = []
    for rows, cols in progress(candidate_minors(st, k, mech.n, limit), desc=f"{k}-minors"):
        blocks = _minor_blocks(js, rows, cols)
        C = [[ops.constant_value(e) for e in row] for row in blocks[0]]
        if any(v is None for row in C for v in row):
            diffs = _dm_direct(js, blocks, order, coefficient)
        else:
            diffs = _dm_adapted(js, blocks, C, order, (tol_rel or 0.0) * max(cmax, 1.0), coefficient)
        out.append(Minor(rows=rows, cols=cols, differentials=diffs))
    return MinorsResult(k=k, order=order, exact=js.exact, tol=tol_rel, seed_count=seed_minor_count(mech, k),
                        formed=len(out), minors=tuple(out), series=js, zero_atol=zero_atol)
