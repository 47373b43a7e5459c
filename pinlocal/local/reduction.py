"""Lyapunov-Schmidt reduction of ``V`` at ``q0`` to the kernel of ``J`` (:mod:`pinlocal.local`, steps 1-2).

``lyapunov_schmidt`` (alias ``reduce``) = pivot choice (:func:`_pivot_choice`) + chord iteration
on truncated series (:func:`_chord_iteration`, one degree gained per step, each step the engine
:func:`pinlocal.expansion.expand` on series in ``u``) + floating noise cleaning
(:func:`_clean_noise`).  See the package docstring for what is guaranteed.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from math import factorial
from typing import Any, Sequence

import flint
import numpy as np

from ..errors import ModelError
from ..expansion import expand
from ..linalg import pivots as _pivots, rank_and_singular_values, rref_pivots as _rref_pivots
from ..mechanism import Mechanism
from ..rings import (FS, QS, FSeriesRing, QSeriesRing, compose_terms, export, float_coeff_matrix,
                     is_zero, linear_combination, poly_dict, to_fmpq)
from ..screws import bracket_c, matmul_c
from ..tolerances import Tolerances

__all__ = ["Reduction", "lyapunov_schmidt", "reduce", "exact_jacobian"]


def exact_jacobian(mechanism: Mechanism) -> flint.fmpq_mat:
    """``J(q0)`` (seed eq. J) as an exact ``fmpq_mat`` of shape ``(6 gamma, n)`` (reference configuration).

    At ``q = 0`` the instantaneous screws are the reference screws, ``S_j(0) = Y_j``;
    the column of joint ``j`` in the block of loop ``l`` is ``s_j Y_j``.
    """
    mech = mechanism.substituted() if mechanism.parameters else mechanism
    rows = [[flint.fmpq(0)] * mech.n for _ in range(6 * mech.gamma)]
    for l, loop in enumerate(mech.loops):
        for j, z in zip(loop.joints, mech.loop_reference_screws(l)):
            for c in range(6):
                rows[6 * l + c][j] += to_fmpq(z[c])
    return flint.fmpq_mat(rows) if rows else flint.fmpq_mat(0, mech.n)


# --------------------------------------------------------------------------
# the reduction
# --------------------------------------------------------------------------


def _inv_fact(k: int, exact: bool) -> Any:
    return flint.fmpq(1, factorial(k)) if exact else 1.0 / factorial(k)


def _log_coordinates(mech: Mechanism, ring: Any, q: np.ndarray | None, K: int) -> list:
    """``xi(x(u)) = vee(log f_l(q0 + x(u)))`` for all loops, truncated at degree ``K`` (6 gamma ring elements).

    ``f_l - I = A = sum_k (1/k!) d^k f_l`` from the engine (seed eqs. dkf, fTaylor);
    ``log(I + A) = sum_m (-1)^(m+1) A^m / m`` (A is O(u), so ``m <= K`` suffices).
    """
    return _log_of(expand(mech, K, q=q, ring=ring, check_closure=False), ring, K)


def _log_of(e: Any, ring: Any, K: int) -> list:
    """:func:`_log_coordinates` of an expansion ``e`` already formed on ``ring`` at order ``K``."""
    out = []
    for l in range(len(e.loops)):
        df = e.loops[l].df
        A = [[linear_combination([_inv_fact(k, ring.exact) for k in range(1, K + 1)], [df[k][a][b] for k in range(1, K + 1)])
              for b in range(4)] for a in range(3)]
        L = [row[:] for row in A]
        P = A
        for m in range(2, K + 1):
            P = matmul_c(P, A)
            c = (flint.fmpq(1, m) if ring.exact else 1.0 / m) * (1 if m % 2 else -1)
            L = [[L[a][b] + (P[a][b] * c if not is_zero(P[a][b]) else 0) for b in range(4)] for a in range(3)]
        out.extend([L[2][1], L[0][2], L[1][0], L[0][3], L[1][3], L[2][3]])
    return out


@dataclass(frozen=True)
class Reduction:
    """Lyapunov-Schmidt reduction of ``V`` at ``q0`` to the kernel coordinates ``u`` (see module docstring).

    Attributes
    ----------
    rank : int
        ``r = rank J(q0)`` (exact for rational models, else SVD with ``tol``).
    d : int
        ``n - r``, the differential DOF = number of kernel coordinates ``u``.
    exact : bool
    tol : float
        Relative tolerance used for floating rank / zero decisions (reported even when exact).
    order : int
        Truncation degree: ``x_of_u`` and ``g`` are correct through total degree ``order`` in ``u``.
    kernel : ndarray of shape (n, d)
        Basis of ``ker J(q0)``: the linear part of ``x_of_u`` (identity in the free rows).
    free : tuple of int
        Joint indices whose displacements are the parameters: ``x[free[k]] = u_k``.
    pivots, rows : tuple of int
        Pivot joints (solved for) and the rows of ``xi`` (index ``6 l + c``) solved.
    x_of_u : list of n series
        ``x(u)``: ``fmpq_mpoly`` in ``u1..ud`` (exact) or :class:`pinlocal.rings.FPoly` in ``d`` variables.
    g : list of series
        Bifurcation equations ``xi_rest(x(u))`` that are not identically zero (same types).
    g_rows : tuple of int
        Row of ``xi`` each ``g`` comes from.
    jacobian : ndarray of shape (6 gamma, n)
        ``J(q0)`` in floats.
    singular_values : ndarray
    residual : float
        Closure residual at ``q0``.
    q : ndarray of shape (n,) or None
        Configuration analysed (``None``: the mechanism's ``q0``).
    tolerances : Tolerances
        All floating thresholds used (``tol`` is ``tolerances.rank``).
    """

    mechanism: Mechanism
    rank: int
    d: int
    exact: bool
    tol: float
    order: int
    kernel: np.ndarray
    free: tuple[int, ...]
    pivots: tuple[int, ...]
    rows: tuple[int, ...]
    x_of_u: list
    g: list
    g_rows: tuple[int, ...]
    jacobian: np.ndarray
    singular_values: np.ndarray
    residual: float
    q: np.ndarray | None
    tolerances: Tolerances = Tolerances()
    _xs: list = field(repr=False, default_factory=list)      # internal graded series (ring elements)
    _ring: Any = field(repr=False, default=None)
    _scale: dict = field(repr=False, default_factory=dict)
    _compose_cache: dict = field(repr=False, compare=False, default_factory=dict)

    @property
    def n(self) -> int:
        return self.mechanism.n

    @property
    def bifurcation_equations(self) -> list:
        """The bifurcation equations ``g(u) = xi_rest(x(u))`` (the seed's reduced system; same as ``g``)."""
        return self.g

    def ring(self, order: int | None = None) -> Any:
        """A truncated-series ring in ``u`` (``QSeriesRing`` / ``FSeriesRing``) of degree ``order``."""
        K = self.order if order is None else order
        return QSeriesRing(self.d, K) if self.exact else FSeriesRing(self.d, K)

    def compose(self, series_in_x: Any, order: int | None = None) -> Any:
        """Substitute ``x = x(u)`` into a polynomial in the joint variables; a series in ``u``.

        Parameters
        ----------
        series_in_x : flint.fmpq_mpoly | FPoly | dict
            ``fmpq_mpoly`` in ``x1..xn`` (the :class:`pinlocal.rings.ExactRing` context; parameters,
            if any, must not occur), an :class:`pinlocal.rings.FPoly` in ``n`` variables, or a dict
            ``{exponents (n ints): coefficient}``.
        order : int, optional
            Truncation degree (default and maximum: ``self.order``).

        Returns
        -------
        fmpq_mpoly in ``u1..ud`` (exact reduction) or FPoly in ``d`` variables, truncated at ``order``.
        """
        K = self.order if order is None else min(order, self.order)
        if K not in self._compose_cache:       # ring, x(u) and its monomials, shared by all calls
            R = self.ring(K)
            self._compose_cache[K] = (R, [_rewrap(x, R) for x in self._xs], {})
        R, xs, monomials = self._compose_cache[K]
        acc = compose_terms(poly_dict(series_in_x, self.n), xs, R, monomials)
        return export(acc, R)

    def jacobian_in_u(self) -> tuple[list[list], list[list], Any]:
        """``J(q0 + x(u))`` truncated at the order, and ``J(q0)``: the engine run once on ``x(u)``.

        ``J(q0 + x) = sum_a d^a J(x) / a!`` (eq. dSk: column ``j`` of loop ``l`` holds the screw
        differentials of joint ``j``); the engine (:func:`pinlocal.expansion.expand`) on the
        series ``x(u)`` yields ``d^a S(x(u))`` directly, so nothing is formed in the ``n`` joint
        variables and nothing is composed afterwards (composition is a ring homomorphism: the
        same series as composing the ``x``-Jacobian with ``x(u)``).

        Returns
        -------
        (Ju, C0, R)
            ``Ju``: ``6 gamma x n`` nested lists of elements of ``R`` (``QS`` / ``FS`` or numbers);
            ``C0``: ``J(q0)`` as numbers (fmpq or float); ``R``: the series ring of degree ``order``.
        """
        hit = self._compose_cache.get("jacobian")
        if hit is not None:
            return hit
        K, n, mech = self.order, self.n, self.mechanism
        R = self.ring(K)
        R._joint = [_rewrap(x, R) for x in self._xs]
        # order 1: only the screw differentials d^a S (a <= K) are needed, not d^k f (eq. dkf)
        e = expand(mech, 1, q=self.q, ring=R, screw_order=K, check_closure=False)
        zero = flint.fmpq(0) if self.exact else 0.0
        Ju: list[list] = [[0] * n for _ in range(6 * mech.gamma)]
        C0: list[list] = [[zero] * n for _ in range(6 * mech.gamma)]
        for l, loop in enumerate(e.loops):
            for i, j in enumerate(loop.joints):
                for c in range(6):
                    C0[6 * l + c][j] = C0[6 * l + c][j] + loop.dS[0][i][c]
        for a in range(K + 1):
            f = _inv_fact(a, self.exact)
            for l, loop in enumerate(e.loops):
                for i, j in enumerate(loop.joints):
                    for c in range(6):
                        v = loop.dS[a][i][c]
                        if not is_zero(v):
                            Ju[6 * l + c][j] = Ju[6 * l + c][j] + (v * f if a > 1 else v)
        self._compose_cache["jacobian"] = (Ju, C0, R)
        return Ju, C0, R

    def x_at(self, u: np.ndarray) -> np.ndarray:
        """Numeric ``x(u)`` (the truncated series), ``u`` of shape ``(d,)`` or ``(B, d)``."""
        u = np.asarray(u, dtype=float)
        C, E = float_coeff_matrix(self._xs, self._ring, self.n)
        mon = np.prod(u[..., None, :] ** E, axis=-1) if self.d else np.ones(u.shape[:-1] + (1,))
        return mon @ C.T

    def g_dicts(self) -> list[dict]:
        """The bifurcation equations as ``{exponents: coefficient}`` dicts (for :func:`germ`)."""
        return [poly_dict(p, self.d) for p in self.g]


@dataclass(frozen=True)
class _Pivots:
    """Step 1 of the reduction: rank, pivot rows/columns and the linear solution at ``q0``.

    ``pivots`` (joints solved for) and ``rows`` (rows of ``xi``) index an invertible block
    ``J_cp`` of ``J(q0)``; ``Mi = J_cp^{-1}`` (nested lists, fmpq or float); ``Kmat`` (n, d) is the
    kernel basis with the identity in the ``free`` rows (nested lists); ``kernel`` its float array.
    """

    rank: int
    pivots: list
    rows: list
    free: list
    Mi: list
    Kmat: list
    kernel: np.ndarray
    singular_values: np.ndarray


def _pivot_choice(mech: Mechanism, Jf: np.ndarray, exact: bool, tol: float) -> _Pivots:
    """Rank of ``J(q0)``, pivot rows/columns (exact rref or QR with pivoting) and ``ker J`` (module docstring, 2)."""
    n = mech.n
    if exact:
        Jq = exact_jacobian(mech)
        r = Jq.rank()
        pivots = _rref_pivots(Jq)
        rows = _rref_pivots(Jq.transpose())
        _, sv = rank_and_singular_values(Jf, tol)
    else:
        r, sv = rank_and_singular_values(Jf, tol)
        pivots = _pivots(Jf, r, exact=False)
        rows = _pivots(Jf.T, r, exact=False)
    free = [j for j in range(n) if j not in pivots]
    d = n - r
    # Mi = J_cp^{-1}, B = J_cf; kernel = [-Mi B; I] in the (pivot; free) rows
    if exact:
        Minv = flint.fmpq_mat([[Jq[a, b] for b in pivots] for a in rows]).inv() if r else None
        Mi = [[Minv[i, k] for k in range(r)] for i in range(r)] if r else []
        B = [[Jq[a, b] for b in free] for a in rows]
        Kmat = [[flint.fmpq(0)] * d for _ in range(n)]
        for k, f in enumerate(free):
            Kmat[f][k] = flint.fmpq(1)
        for i, pvt in enumerate(pivots):
            for k in range(d):
                Kmat[pvt][k] = -sum((Mi[i][a] * B[a][k] for a in range(r)), flint.fmpq(0))
        kernel = np.array([[float(v) for v in row] for row in Kmat]).reshape(n, d)
    else:
        Jcp = Jf[np.ix_(rows, pivots)]
        Mi = np.linalg.inv(Jcp).tolist() if r else []
        kernel = np.zeros((n, d))
        for k, f in enumerate(free):
            kernel[f, k] = 1.0
        if r:
            kernel[pivots, :] = -np.linalg.solve(Jcp, Jf[np.ix_(rows, free)])
        Kmat = kernel.tolist()
    return _Pivots(r, pivots, rows, free, Mi, Kmat, kernel, sv)


def _linear_series(P: _Pivots, R: Any, n: int) -> list:
    """``x(u) = K u`` (the linear part) as series of ``R``."""
    d = n - P.rank
    xs: list = []
    for i in range(n):
        acc: Any = 0
        for k in range(d):
            if P.Kmat[i][k] != 0:
                acc = acc + R.var(k) * P.Kmat[i][k]
        xs.append(acc)
    return xs


def _rewrap(x: Any, R: Any) -> Any:
    """A series element of another truncation degree as an element of ``R`` (numbers unchanged)."""
    if isinstance(x, QS):
        return R.wrap(x.p)
    if isinstance(x, FS):
        return R.wrap(x.c)
    return x


def _continues(previous: "Reduction | None", mech: Mechanism, qv: np.ndarray | None, exact: bool,
               P: _Pivots, tols: Tolerances, order: int) -> bool:
    """Whether ``previous`` is a lower-order reduction of the same problem whose ``x(u)`` can be continued."""
    return (previous is not None and previous.order < order and previous.rank == P.rank
            and previous.exact == exact and previous.pivots == tuple(P.pivots) and previous.rows == tuple(P.rows)
            and previous.tolerances == tols and previous.mechanism is mech
            and ((previous.q is None and qv is None)
                 or (previous.q is not None and qv is not None and np.array_equal(previous.q, qv))))


def _degree_scale(xi: list, R: Any, k: int) -> float:
    """Largest coefficient of degree ``k`` among the floating series ``xi`` (0 if none)."""
    lo, hi = R.off[k], R.off[k + 1]
    return max((float(np.max(np.abs(v.c[lo:hi]))) for v in xi if isinstance(v, FS) and hi > lo), default=0.0)


def _chord_iteration(mech: Mechanism, qv: np.ndarray | None, P: _Pivots, xs: list, Rfull: Any,
                     j_start: int, order: int, exact: bool, scale: dict) -> tuple[list, Any]:
    """Chord iteration ``x_p <- x_p - J_cp^{-1} xi_c(x(u))`` (module docstring, 2); one degree per step.

    ``xs`` (series of ``Rfull``) is correct through degree ``j_start`` and updated in place through
    ``order``; ``scale`` collects the size of every degree of ``xi`` (floats).  Returns ``(xi, R)``:
    the log coordinates of the final ``x(u)`` at degree ``order`` and their ring.
    """
    d = mech.n - P.rank

    def run(K: int) -> tuple[list, Any]:
        R = QSeriesRing(d, K) if exact else FSeriesRing(d, K)
        R._joint = [_rewrap(x, R) for x in xs]
        return _log_coordinates(mech, R, qv, K), R

    if d > 0 and P.rank > 0:
        for j in range(j_start, order):
            xi, R = run(j + 1)
            if not exact:
                scale[j + 1] = _degree_scale(xi, R, j + 1)
            corr = [linear_combination(P.Mi[i], [xi[c] for c in P.rows]) for i in range(P.rank)]
            for i, pvt in enumerate(P.pivots):
                if not is_zero(corr[i]):
                    xs[pvt] = xs[pvt] - _rewrap(corr[i], Rfull)
    if d == 0:
        return [], Rfull
    xi, R = run(order)
    if not exact and order >= 2:
        scale.setdefault(order, _degree_scale(xi, R, order))
    return xi, R


def _dexpinv_coefficients(s: int) -> list:
    """Taylor coefficients ``b_k = B_k / k!`` of ``z / (e^z - 1)``, ``k = 0..s`` (``b_1 = -1/2``), as fmpq."""
    b = [flint.fmpq(1)]
    for k in range(1, s + 1):
        b.append(-sum((b[i] * flint.fmpq(1, factorial(k - i + 1)) for i in range(k)), flint.fmpq(0)))
    return b


def _log_jacobian(e: Any, xi: list, cols: Sequence[int], s: int, gamma: int) -> tuple[list, list]:
    """``d xi / d x_j`` along ``x(u)`` for the joints ``cols``, through degree ``s``: ``(D0, N)``.

    ``d xi_l = dexp^{-1}_{xi_l} (J_l(q0 + x) dx)`` with the right-trivialised
    ``dexp^{-1}_X = sum_k b_k ad_X^k`` (:func:`_dexpinv_coefficients`) and the screw Jacobian
    ``J_l(q0 + x) = sum_a d^a S / a!`` of the expansion ``e`` (eq. dSk; ``(d f) f^-1 = hat(J dx)``).
    ``xi = O(u^2)`` (the linear part of ``x(u)`` is in ``ker J(q0)``), so ``2 k <= s`` suffices.
    ``D0`` (numbers) is ``J(q0)`` on those columns, ``N`` (series, no constant term) the rest;
    both ``6 gamma x len(cols)``.
    """
    b = _dexpinv_coefficients(s // 2)
    where = {j: t for t, j in enumerate(cols)}
    D0: list[list] = [[flint.fmpq(0)] * len(cols) for _ in range(6 * gamma)]
    N: list[list] = [[0] * len(cols) for _ in range(6 * gamma)]
    for l, loop in enumerate(e.loops):
        X = xi[6 * l:6 * l + 6]
        const: dict = {}
        var: dict = {}
        for i, j in enumerate(loop.joints):
            t = where.get(j)
            if t is None:
                continue
            c0 = const.setdefault(t, [flint.fmpq(0)] * 6)
            cn = var.setdefault(t, [0] * 6)
            for c in range(6):
                c0[c] = c0[c] + loop.dS[0][i][c]
            for a in range(1, s + 1):
                f = _inv_fact(a, True)
                for c in range(6):
                    v = loop.dS[a][i][c]
                    if not is_zero(v):
                        cn[c] = cn[c] + (v * f if a > 1 else v)
        for t in const:
            acc = list(var[t])
            Y = [const[t][c] + var[t][c] for c in range(6)]
            for k in range(1, len(b)):
                Y = bracket_c(X, Y)
                if b[k] != 0:
                    acc = [acc[c] + Y[c] * b[k] for c in range(6)]
            for c in range(6):
                D0[6 * l + c][t] = const[t][c]
                N[6 * l + c][t] = acc[c]
    return D0, N


def _newton_iteration(mech: Mechanism, qv: np.ndarray | None, P: _Pivots, xs: list, Rfull: Any,
                      j_start: int, order: int) -> tuple[list, Any]:
    """Exact models: Newton's method on ``xi_c(x_p, u) = 0``, the correct degree ``j -> 2 j + 1`` per step.

    Same contract as :func:`_chord_iteration` (same ``x(u)`` and ``xi``: the truncated solution is
    unique and exact arithmetic does not depend on the way to it).  A step from ``x`` correct
    through ``j`` runs the engine once at ``K' = min(2 j + 1, order)`` and solves
    ``xi_c(x) + (d xi_c / d x_p) delta = 0`` for ``delta = O(u^(j+1))`` (the quadratic term is
    ``O(u^(2 j + 2))``) by the chord fixed point ``delta <- -J_cp^{-1} (xi_c + N delta)`` (one degree
    per pass, products of series only, no engine run).  At the last step ``xi(x + delta) =
    xi + (d xi / d x_p) delta`` through ``order``, so no final run is needed.  Engine runs:
    ``O(log order)`` instead of ``order``.
    """
    d = mech.n - P.rank
    j = j_start
    r = P.rank
    while True:
        K = min(2 * j + 1, order)
        R = QSeriesRing(d, K)
        R._joint = [_rewrap(x, R) for x in xs]
        e = expand(mech, K, q=qv, ring=R, check_closure=False)
        xi = _log_of(e, R, K)
        D0, N = _log_jacobian(e, xi, P.pivots, K - j - 1, mech.gamma)
        res = [xi[c] for c in P.rows]
        delta = [linear_combination(P.Mi[i], res) for i in range(r)]
        delta = [-v for v in delta]
        for _ in range(K - j - 1):            # one more correct degree per pass
            Nd = [linear_combination(delta, N[c]) for c in P.rows]
            delta = [-linear_combination(P.Mi[i], [res[a] + Nd[a] for a in range(r)]) for i in range(r)]
        for i, pvt in enumerate(P.pivots):
            if not is_zero(delta[i]):
                xs[pvt] = xs[pvt] + _rewrap(delta[i], Rfull)
        if K == order:
            for row in range(len(xi)):
                upd = linear_combination(D0[row], delta) + linear_combination(delta, N[row])
                xi[row] = xi[row] + upd
            return xi, R
        j = K


def _clean_noise(xi: list, R: Any, xs: list, Rfull: Any, scale: dict, tols: Tolerances) -> tuple[list, list]:
    """Floating: zero the coefficients below ``tols.zero`` times the size of the terms of their degree.

    The size of a degree is at least ``tols.noise_floor`` times the largest one (a degree whose
    terms all cancel is not its own reference); ``x(u)`` is cleaned at ``zero * noise_floor``.
    """
    thr = np.zeros(R.N)
    ref = max(scale.values()) if scale else 1.0
    for k in range(R.K + 1):
        thr[R.off[k]:R.off[k + 1]] = tols.zero * max(scale.get(k, 0.0), tols.noise_floor * ref, 1e-300)
    cleaned = []
    for v in xi:
        if isinstance(v, FS):
            c = v.c.copy()
            c[np.abs(c) <= thr] = 0.0
            cleaned.append(FS(R, c))
        else:
            cleaned.append(v)
    xs_clean = []
    for x in xs:
        if isinstance(x, FS):
            c = x.c.copy()
            c[np.abs(c) <= tols.zero * tols.noise_floor] = 0.0
            xs_clean.append(FS(Rfull, c))
        else:
            xs_clean.append(x)
    return cleaned, xs_clean


def lyapunov_schmidt(mechanism: Mechanism, order: int, q: Sequence[float] | None = None,
                     tol: "float | Tolerances | None" = None, *, previous: "Reduction | None" = None) -> Reduction:
    """Reduce ``V`` at ``q`` to its bifurcation equations in the kernel coordinates (module docstring, 1-2).

    Parameters
    ----------
    mechanism : Mechanism
        Parameters are substituted by their values.
    order : int
        Truncation degree ``K >= 1`` of ``x(u)`` and ``g(u)``.
    q : array_like of shape (n,), optional
        Configuration (default: the mechanism's ``q0``).  Must close the loops
        (:class:`~pinlocal.errors.NotClosedError` otherwise).  A non-reference ``q``
        makes the computation floating (screws ``S_i(q)``, seed eq. Si).
    tol : float or Tolerances, optional
        Relative tolerance of the floating rank (singular values below ``tol * s_max``
        are zero) and of zero coefficients (relative to the size of the terms of the
        same degree); default :data:`~pinlocal.tolerances.DEFAULT_TOL`.  A
        :class:`~pinlocal.tolerances.Tolerances` sets every threshold.
    previous : Reduction, optional
        A reduction of the same mechanism, configuration and tolerances at a lower order:
        its ``x(u)`` (correct through its order) is continued instead of recomputed.

    Returns
    -------
    Reduction

    Examples
    --------
    >>> import pinlocal
    >>> red = lyapunov_schmidt(pinlocal.load(pinlocal.model_path("four_bar")), 3)
    >>> red.rank, red.d, red.free
    (2, 2, (2, 3))
    >>> [str(p) for p in red.g]     # one bifurcation equation: two lines through 0
    ['-u1*u2 - u2^2']
    """
    if not isinstance(order, int) or order < 1:
        raise ModelError(f"{mechanism.source or mechanism.name}: order must be an integer >= 1")
    mech = mechanism.substituted() if mechanism.parameters else mechanism
    tols = Tolerances.coerce(tol)
    qv = None if q is None else np.asarray(q, dtype=float)
    if qv is not None and mech.q0 is None and not np.any(qv):
        qv = None
    residual = mech.require_closed(qv)
    exact = mech.exact and qv is None
    n = mech.n
    Jf = mech.jacobian(qv)
    P = _pivot_choice(mech, Jf, exact, tols.rank)
    d = n - P.rank
    # graded series x(u), stored in the ring of the full order
    Rfull = QSeriesRing(d, order) if exact else FSeriesRing(d, order)
    xs = _linear_series(P, Rfull, n)
    scale = {1: float(np.max(np.abs(Jf))) if Jf.size else 1.0}
    j_start = 1
    if _continues(previous, mech, qv, exact, P, tols, order):
        xs = [_rewrap(x, Rfull) for x in previous._xs]
        scale.update(previous._scale)
        j_start = previous.order
    if exact and d > 0 and P.rank > 0:
        xi, R = _newton_iteration(mech, qv, P, xs, Rfull, j_start, order)
    else:
        xi, R = _chord_iteration(mech, qv, P, xs, Rfull, j_start, order, exact, scale)
    if not exact and d > 0:
        xi, xs = _clean_noise(xi, R, xs, Rfull, scale, tols)
    g, g_rows = [], []
    for i in (i for i in range(len(xi)) if i not in P.rows):
        if not is_zero(xi[i]):
            g.append(export(xi[i], R))
            g_rows.append(i)
    x_of_u = [export(x, Rfull) for x in xs]
    return Reduction(mechanism=mech, rank=P.rank, d=d, exact=exact, tol=tols.rank, order=order,
                     kernel=P.kernel, free=tuple(P.free), pivots=tuple(P.pivots), rows=tuple(P.rows),
                     x_of_u=x_of_u, g=g, g_rows=tuple(g_rows), jacobian=Jf, singular_values=P.singular_values,
                     residual=residual, q=qv, tolerances=tols, _xs=xs, _ring=Rfull, _scale=dict(scale))


reduce = lyapunov_schmidt     # the first release's name (kept: public API)
