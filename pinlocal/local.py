"""Reduction of the c-space germ to the kernel of J (Lyapunov-Schmidt) and real classification of germs.

Method (documented guarantees)
------------------------------
1. **Log coordinates.**  For each loop the constraint ``f_l(q0 + x) = I`` is
   replaced by ``xi_l(x) = vee(log f_l(q0 + x)) = 0`` (six equations per loop,
   ``log(I + A) = A - A^2/2 + A^3/3 - ...`` with ``A = T_1 + ... + T_K`` the
   engine's Taylor terms, seed eqs. fTaylor, dkf).  ``log`` is a local
   diffeomorphism at ``I``, so ``{xi = 0}`` is ``V`` near ``q0``; the linear
   part of ``xi`` is ``J(q0) x`` exactly (seed eq. J).
2. **Implicit function theorem on truncated power series.**  ``r = rank J``;
   ``r`` independent rows ``c`` and pivot columns ``p`` of ``J`` are chosen
   (exact rref for rational models, QR with column pivoting for floats); the
   ``d = n - r`` free joint coordinates are the parameters, ``x_f = u``.  The
   pivot coordinates ``x_p = w(u)`` solve ``xi_c(x) = 0`` order by order by the
   chord iteration ``x_p <- x_p - J_cp^{-1} xi_c(x(u))`` (one degree gained per
   step; each step runs the engine :func:`pinlocal.expansion.expand` on
   truncated series in ``u``).  ``u -> x(u)`` is the analytic parametrisation of
   the smooth d-manifold ``{xi_c = 0}`` and ``V = x({g = 0})`` near ``q0`` with
   the *bifurcation equations* ``g(u) = xi_rest(x(u))`` (no constant or linear
   terms).  Everything is exact (python-flint ``fmpq_mpoly``) for rational
   models and correct through total degree ``order`` in ``u``.
3. **Real germs** ``{g = 0} subset R^d`` (:func:`germ`): ``d <= 1`` is decided
   directly; ``d = 2`` by the real Newton-Puiseux algorithm with precision
   tracking (every Newton-polygon edge used is certified by the known terms of
   degree ``<= order``; rational tangent data are handled exactly, the rest in
   floating point), each real half-branch of one equation checked against all
   others; equations with a non-vanishing linear part are eliminated first (any
   ``d``); ``d >= 3`` without linear terms: an isolated point is certified when the
   lowest-order forms have no common real zero on the unit sphere (numerical minimisation);
   otherwise the common zeros are searched (multi-start) and, when all are non-degenerate,
   each gives one smooth curve (implicit function theorem after a weighted blow-up), checked
   against all equations; a degenerate tangent direction raises.  A germ that the available order does not determine raises
   :class:`~pinlocal.errors.UnsupportedError` (the caller raises the order).

What is guaranteed, and to which order
--------------------------------------
* ``x(u)`` and ``g(u)`` are the exact Taylor polynomials through degree ``order``
  (exact models; floats: up to the reported tolerance).
* ``d = 0``: isolated, exactly.  ``d = 1``: isolated iff some ``g`` has a non-zero term of
  degree ``<= order`` (rigorous); if all vanish through ``order`` the germ is reported regular
  (``V`` a smooth curve) -- this rests on the order, and :func:`pinlocal.analysis.analyze`
  re-checks it numerically on the true ``V``.  Same for ``d >= 2`` with ``g`` vanishing.
* ``d = 2`` with some ``g != 0``: the real half-branches of the chosen equation are exact
  consequences of its terms of degree ``<= order`` (edges certified, multiplicities exact for
  rational data, clustered with relative distance ``Tolerances.root_cluster`` (1e-5) otherwise);
  membership in the other equations is checked to the available precision (relative
  ``Tolerances.membership``, 1e-7), i.e. a branch that leaves
  another equation only beyond degree ``order`` is not excluded.  Smooth = no fractional
  Puiseux exponent.
* Tangent-cone contact orders (``K^i``, :mod:`pinlocal.cones`): exact for a single
  bifurcation equation, a certified lower bound (realised by an actual arc) otherwise.

Series conventions: the kernel coordinates ``u = x[free]`` are joint displacements; exact
series are ``fmpq_mpoly`` in ``u1..ud``; floating ones :class:`pinlocal.rings.FPoly`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache
from itertools import combinations_with_replacement
from math import comb, factorial
from typing import Any, Callable, Sequence

import flint
import numpy as np
import sympy as sp

from .errors import ModelError, UnsupportedError
from .expansion import expand
from .linalg import numerical_rank, pivots as _pivots, rank_and_singular_values, rref_pivots as _rref_pivots
from .mechanism import Mechanism
from .screws import matmul_c
from .tolerances import DEFAULT_TOL, Tolerances

__all__ = ["Reduction", "reduce", "Germ", "HalfBranch", "ConeLine", "germ", "DEFAULT_TOL", "Tolerances",
           "exact_jacobian", "QSeriesRing", "FSeriesRing", "to_fmpq", "poly_dict"]



def to_fmpq(v: Any) -> flint.fmpq:
    """An exact rational (int, fmpq, sympy Rational, rational string) as ``fmpq``."""
    if isinstance(v, flint.fmpq):
        return v
    if isinstance(v, int):
        return flint.fmpq(v)
    return _sympy_to_fmpq(v)


@lru_cache(maxsize=4096)
def _sympy_to_fmpq(v: Any) -> flint.fmpq:
    r = sp.Rational(sp.nsimplify(v) if isinstance(v, str) else v)
    return flint.fmpq(int(r.p), int(r.q))


# --------------------------------------------------------------------------
# exact
# --------------------------------------------------------------------------

class QSeriesRing:
    """Exact truncated series in ``d`` variables, total degree ``<= K``."""

    exact = True

    def __init__(self, d: int, K: int, joint_series: Sequence[Any] | None = None):
        self.d, self.K = d, K
        self.ctx = flint.fmpq_mpoly_ctx.get(("t",) + tuple(f"u{i + 1}" for i in range(d)), "deglex")
        g = self.ctx.gens()
        self.t, self.u = g[0], g[1:]
        self.T = self.t ** (K + 1)
        self.uctx = flint.fmpq_mpoly_ctx.get(tuple(f"u{i + 1}" for i in range(d)) or ("u1",), "deglex")
        self._joint = list(joint_series) if joint_series is not None else None

    # ring protocol of pinlocal.rings (used by expansion.expand)
    def constant(self, value: Any, joints: Sequence[int] = ()) -> Any:
        return to_fmpq(value)

    def zero(self, joints: Sequence[int] = ()) -> Any:
        return 0

    def variables(self, joints: Sequence[int]) -> list:
        return [self._joint[j] for j in joints]

    def wrap(self, p: flint.fmpq_mpoly) -> "QS":
        return QS(self, p % self.T)

    def var(self, i: int) -> "QS":
        return QS(self, self.t * self.u[i])

    def from_u(self, p: flint.fmpq_mpoly) -> "QS":
        """Lift an ``fmpq_mpoly`` in ``u1..ud`` (any context with ``d`` generators)."""
        out = {}
        for mon, c in p.terms():
            out[(sum(mon),) + tuple(mon)] = c
        return self.wrap(self.ctx.from_dict(out) if out else self.ctx.constant(0))

    def to_u(self, s: Any) -> flint.fmpq_mpoly:
        """Drop the grading variable: an ``fmpq_mpoly`` in ``u1..ud``."""
        if not isinstance(s, QS):
            return self.uctx.constant(to_fmpq(s))
        out = {}
        for mon, c in s.p.terms():
            out[tuple(mon[1:]) if self.d else (0,)] = c
        return self.uctx.from_dict(out) if out else self.uctx.constant(0)


class QS:
    """Element of :class:`QSeriesRing`."""

    __slots__ = ("R", "p")

    def __init__(self, R: QSeriesRing, p: flint.fmpq_mpoly):
        self.R, self.p = R, p

    def __add__(self, o: Any) -> "QS":
        return QS(self.R, self.p + (o.p if isinstance(o, QS) else o))

    __radd__ = __add__

    def __sub__(self, o: Any) -> "QS":
        return QS(self.R, self.p - (o.p if isinstance(o, QS) else o))

    def __rsub__(self, o: Any) -> "QS":
        return QS(self.R, o - self.p)

    def __neg__(self) -> "QS":
        return QS(self.R, -self.p)

    def __mul__(self, o: Any) -> Any:
        if isinstance(o, QS):
            return QS(self.R, (self.p * o.p) % self.R.T)
        if o == 0:
            return 0
        return QS(self.R, self.p * o)

    __rmul__ = __mul__

    def is_zero(self) -> bool:
        return self.p.is_zero()


# --------------------------------------------------------------------------
# floating
# --------------------------------------------------------------------------

@lru_cache(maxsize=None)
def graded_monomials(d: int, K: int) -> tuple[np.ndarray, np.ndarray]:
    """Exponents of all monomials of degree ``<= K`` in ``d`` variables, graded; and the degree offsets.

    Returns ``(E, off)``: ``E`` of shape ``(N, d)``; monomials of degree ``k`` are ``E[off[k]:off[k+1]]``.
    """
    rows, off = [], [0]
    for k in range(K + 1):
        for idx in combinations_with_replacement(range(d), k):
            e = [0] * d
            for i in idx:
                e[i] += 1
            rows.append(e)
        off.append(len(rows))
    return np.array(rows, dtype=np.int64).reshape(len(rows), d), np.array(off)


@lru_cache(maxsize=None)
def _mul_table(d: int, K: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    E, off = graded_monomials(d, K)
    N = len(E)
    deg = E.sum(1)
    lookup = {tuple(r): i for i, r in enumerate(E.tolist())}
    I, J, L = [], [], []
    for a in range(N):
        for b in range(N):
            if deg[a] + deg[b] <= K:
                I.append(a)
                J.append(b)
                L.append(lookup[tuple((E[a] + E[b]).tolist())])
    return np.array(I), np.array(J), np.array(L)


class FSeriesRing:
    """Floating truncated series in ``d`` variables, total degree ``<= K``."""

    exact = False

    def __init__(self, d: int, K: int, joint_series: Sequence[Any] | None = None):
        self.d, self.K = d, K
        self.E, self.off = graded_monomials(d, K)
        self.N = len(self.E)
        self._tab = _mul_table(d, K)
        self._joint = list(joint_series) if joint_series is not None else None

    def constant(self, value: Any, joints: Sequence[int] = ()) -> float:
        return float(value)

    def zero(self, joints: Sequence[int] = ()) -> float:
        return 0.0

    def variables(self, joints: Sequence[int]) -> list:
        return [self._joint[j] for j in joints]

    def wrap(self, c: np.ndarray) -> "FS":
        """From a coefficient vector over the graded monomials of *some* degree bound (re-truncated)."""
        out = np.zeros(self.N)
        m = min(len(c), self.N)
        out[:m] = c[:m]
        return FS(self, out)

    def var(self, i: int) -> "FS":
        c = np.zeros(self.N)
        c[1 + i] = 1.0
        return FS(self, c)

    def coeffs(self, s: Any) -> np.ndarray:
        if isinstance(s, FS):
            return s.c
        out = np.zeros(self.N)
        out[0] = float(s)
        return out


class FS:
    """Element of :class:`FSeriesRing`."""

    __slots__ = ("R", "c")

    def __init__(self, R: FSeriesRing, c: np.ndarray):
        self.R, self.c = R, c

    def __add__(self, o: Any) -> "FS":
        if isinstance(o, FS):
            return FS(self.R, self.c + o.c)
        c = self.c.copy()
        c[0] += o
        return FS(self.R, c)

    __radd__ = __add__

    def __sub__(self, o: Any) -> "FS":
        if isinstance(o, FS):
            return FS(self.R, self.c - o.c)
        c = self.c.copy()
        c[0] -= o
        return FS(self.R, c)

    def __rsub__(self, o: Any) -> "FS":
        return (-self) + o

    def __neg__(self) -> "FS":
        return FS(self.R, -self.c)

    def __mul__(self, o: Any) -> Any:
        if isinstance(o, FS):
            I, J, L = self.R._tab
            return FS(self.R, np.bincount(L, weights=self.c[I] * o.c[J], minlength=self.R.N))
        o = float(o)
        if o == 0.0:
            return 0.0
        return FS(self.R, self.c * o)

    __rmul__ = __mul__


# --------------------------------------------------------------------------
# Jacobian at q0 and the choice of equations / coordinates
# --------------------------------------------------------------------------

def exact_jacobian(mechanism: Mechanism) -> flint.fmpq_mat:
    """``J(q0)`` (seed eq. J) as an exact ``fmpq_mat`` of shape ``(6 gamma, n)`` (reference configuration).

    At ``q = 0`` the instantaneous screws are the reference screws, ``S_j(0) = Y_j``;
    the column of joint ``j`` in the block of loop ``l`` is ``s_j Y_j``.
    """
    mech = mechanism.substituted() if mechanism.parameters else mechanism
    rows = [[flint.fmpq(0)] * mech.n for _ in range(6 * mech.gamma)]
    for l, loop in enumerate(mech.loops):
        for j, s in zip(loop.joints, loop.signs):
            for c in range(6):
                rows[6 * l + c][j] += s * to_fmpq(sp.sympify(mech.joints[j].screw[c]))
    return flint.fmpq_mat(rows) if rows else flint.fmpq_mat(0, mech.n)


# --------------------------------------------------------------------------
# the reduction
# --------------------------------------------------------------------------

def _inv_fact(k: int, exact: bool) -> Any:
    return flint.fmpq(1, factorial(k)) if exact else 1.0 / factorial(k)


def _lin(coeffs: Sequence[Any], items: Sequence[Any]) -> Any:
    acc: Any = 0
    for a, b in zip(coeffs, items):
        if a != 0 and not (isinstance(b, (int, float, flint.fmpq)) and b == 0):
            acc = acc + b * a
    return acc


def _log_coordinates(mech: Mechanism, ring: Any, q: np.ndarray | None, K: int) -> list:
    """``xi(x(u)) = vee(log f_l(q0 + x(u)))`` for all loops, truncated at degree ``K`` (6 gamma ring elements).

    ``f_l - I = A = sum_k (1/k!) d^k f_l`` from the engine (seed eqs. dkf, fTaylor);
    ``log(I + A) = sum_m (-1)^(m+1) A^m / m`` (A is O(u), so ``m <= K`` suffices).
    """
    e = expand(mech, K, q=q, ring=ring, check_closure=False)
    out = []
    for l in range(mech.gamma):
        df = e.loops[l].df
        A = [[_lin([_inv_fact(k, ring.exact) for k in range(1, K + 1)], [df[k][a][b] for k in range(1, K + 1)])
              for b in range(4)] for a in range(3)]
        L = [row[:] for row in A]
        P = A
        for m in range(2, K + 1):
            P = matmul_c(P, A)
            c = (flint.fmpq(1, m) if ring.exact else 1.0 / m) * (1 if m % 2 else -1)
            L = [[L[a][b] + (P[a][b] * c if not _is_zero(P[a][b]) else 0) for b in range(4)] for a in range(3)]
        out.extend([L[2][1], L[0][2], L[1][0], L[0][3], L[1][3], L[2][3]])
    return out


def _is_zero(v: Any) -> bool:
    if isinstance(v, QS):
        return v.p.is_zero()
    if isinstance(v, FS):
        return not np.any(v.c)
    return v == 0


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

    @property
    def n(self) -> int:
        return self.mechanism.n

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
        R = self.ring(K)
        terms = poly_dict(series_in_x, self.n)
        xs = [R.wrap(x.p) if isinstance(x, QS) else (R.wrap(x.c) if isinstance(x, FS) else x) for x in self._xs]
        acc = _compose_terms(terms, xs, R)
        return _export(acc, R)

    def x_at(self, u: np.ndarray) -> np.ndarray:
        """Numeric ``x(u)`` (the truncated series), ``u`` of shape ``(d,)`` or ``(B, d)``."""
        u = np.asarray(u, dtype=float)
        C, E = _float_coeff_matrix(self._xs, self._ring, self.n)
        mon = np.prod(u[..., None, :] ** E, axis=-1) if self.d else np.ones(u.shape[:-1] + (1,))
        return mon @ C.T

    def g_dicts(self) -> list[dict]:
        """The bifurcation equations as ``{exponents: coefficient}`` dicts (for :func:`germ`)."""
        return [poly_dict(p, self.d) for p in self.g]


def _float_coeff_matrix(xs: list, R: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    E, off = graded_monomials(R.d, R.K)
    C = np.zeros((n, len(E)))
    lookup = {tuple(r): i for i, r in enumerate(E.tolist())}
    for i, x in enumerate(xs):
        if isinstance(x, FS):
            C[i, :len(x.c)] = x.c
        elif isinstance(x, QS):
            for mon, c in x.p.terms():
                C[i, lookup[tuple(mon[1:])]] = float(c)
    return C, E


def _export(s: Any, R: Any) -> Any:
    from .rings import FPoly
    if R.exact:
        return R.to_u(s)
    c = R.coeffs(s)
    out = {}
    for k in range(R.K + 1):
        v = c[R.off[k]:R.off[k + 1]]
        if np.any(v):
            out[k] = v.copy()
    return FPoly(R.d, out)


def poly_dict(p: Any, nvars: int) -> dict:
    """``{exponents: coefficient}`` of an ``fmpq_mpoly`` / ``FPoly`` / :class:`QS` / :class:`FS` / dict.

    Exponents are cut to the first ``nvars`` variables (an ``fmpq_mpoly`` with extra
    parameter generators must not use them).
    """
    from .rings import FPoly, monomials
    if isinstance(p, dict):
        return {tuple(k): v for k, v in p.items() if v != 0}
    if isinstance(p, QS):
        return {tuple(int(e) for e in m[1:]): c for m, c in p.p.terms()}
    if isinstance(p, FS):
        E, _ = graded_monomials(p.R.d, p.R.K)
        return {tuple(int(a) for a in E[i]): float(p.c[i]) for i in np.nonzero(p.c)[0]}
    if isinstance(p, FPoly):
        out = {}
        for dgr, v in p.c.items():
            E = monomials(p.m, dgr)
            for i in np.nonzero(v)[0]:
                out[tuple(int(a) for a in E[i])] = float(v[i])
        return out
    if isinstance(p, flint.fmpq_mpoly):
        out = {}
        for m, c in p.terms():
            m = tuple(int(e) for e in m)
            if any(m[nvars:]):
                raise ModelError("compose: the polynomial still contains symbolic parameters")
            out[m[:nvars]] = c
        return out
    if isinstance(p, (int, float, flint.fmpq)):
        return {} if p == 0 else {(0,) * nvars: p}
    raise TypeError(f"unsupported polynomial type {type(p).__name__}")


def _compose_terms(terms: dict, xs: Sequence[Any], R: Any) -> Any:
    """``sum_a c_a prod_i xs[i]^a_i`` in the truncated ring ``R`` (powers cached)."""
    cache: dict[tuple[int, int], Any] = {}

    def power(i: int, e: int) -> Any:
        if e == 0:
            return 1
        if e == 1:
            return xs[i]
        key = (i, e)
        if key not in cache:
            cache[key] = power(i, e - 1) * xs[i]
        return cache[key]

    acc: Any = 0
    for mon, c in terms.items():
        t: Any = R.constant(c) if R.exact else float(c)
        for i, e in enumerate(mon):
            if e:
                t = t * power(i, e)
                if _is_zero(t):
                    break
        if not _is_zero(t):
            acc = acc + t
    return acc


def reduce(mechanism: Mechanism, order: int, q: Sequence[float] | None = None,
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
        same degree); default :data:`DEFAULT_TOL`.  A :class:`~pinlocal.tolerances.Tolerances`
        sets every threshold.
    previous : Reduction, optional
        A reduction of the same mechanism, configuration and tolerance at a lower order:
        its ``x(u)`` (correct through its order) is continued instead of recomputed.

    Returns
    -------
    Reduction

    Examples
    --------
    >>> import pinlocal
    >>> red = reduce(pinlocal.load(pinlocal.model_path("four_bar")), 3)
    >>> red.rank, red.d, red.free
    (2, 2, (2, 3))
    >>> [str(p) for p in red.g]     # one bifurcation equation: two lines through 0
    ['-u1*u2 - u2^2']
    """
    if not isinstance(order, int) or order < 1:
        raise ModelError(f"{mechanism.source or mechanism.name}: order must be an integer >= 1")
    mech = mechanism.substituted() if mechanism.parameters else mechanism
    tols = Tolerances.coerce(tol)
    tol = tols.rank
    qv = None if q is None else np.asarray(q, dtype=float)
    if qv is not None and mech.q0 is None and not np.any(qv):
        qv = None
    residual = mech.require_closed(qv)
    exact = mech.exact and qv is None
    n = mech.n
    Jf = mech.jacobian(qv)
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
    # M = J_cp^{-1}, B = J_cf
    if exact:
        Jcp = flint.fmpq_mat([[Jq[a, b] for b in pivots] for a in rows]) if r else None
        Minv = Jcp.inv() if r else None
        Mi = [[Minv[i, k] for k in range(r)] for i in range(r)] if r else []
        B = [[Jq[a, b] for b in free] for a in rows]
        Kmat_q = [[flint.fmpq(0)] * d for _ in range(n)]
        for k, f in enumerate(free):
            Kmat_q[f][k] = flint.fmpq(1)
        for i, pvt in enumerate(pivots):
            for k in range(d):
                Kmat_q[pvt][k] = -sum((Mi[i][a] * B[a][k] for a in range(r)), flint.fmpq(0))
        kernel = np.array([[float(v) for v in row] for row in Kmat_q]).reshape(n, d)
    else:
        Jcp = Jf[np.ix_(rows, pivots)]
        Mi = np.linalg.inv(Jcp).tolist() if r else []
        kernel = np.zeros((n, d))
        for k, f in enumerate(free):
            kernel[f, k] = 1.0
        if r:
            kernel[pivots, :] = -np.linalg.solve(Jcp, Jf[np.ix_(rows, free)])
        Kmat_q = kernel.tolist()
    Mi_rows = Mi

    # graded series x(u), stored in the ring of the full order
    Rfull = QSeriesRing(d, order) if exact else FSeriesRing(d, order)
    xs: list = []
    for i in range(n):
        acc: Any = 0
        for k in range(d):
            if Kmat_q[i][k] != 0:
                acc = acc + Rfull.var(k) * Kmat_q[i][k]
        xs.append(acc)
    scale = {1: float(np.max(np.abs(Jf))) if Jf.size else 1.0}
    j_start = 1
    if (previous is not None and previous.order < order and previous.rank == r and previous.exact == exact
            and previous.pivots == tuple(pivots) and previous.rows == tuple(rows) and previous.tolerances == tols
            and previous.mechanism is mech
            and ((previous.q is None and qv is None)
                 or (previous.q is not None and qv is not None and np.array_equal(previous.q, qv)))):
        xs = [Rfull.wrap(x.p) if isinstance(x, QS) else (Rfull.wrap(x.c) if isinstance(x, FS) else x)
              for x in previous._xs]
        scale.update(previous._scale)
        j_start = previous.order

    def run(K: int) -> list:
        R = QSeriesRing(d, K) if exact else FSeriesRing(d, K)
        R._joint = [R.wrap(x.p) if isinstance(x, QS) else (R.wrap(x.c) if isinstance(x, FS) else x) for x in xs]
        return _log_coordinates(mech, R, qv, K), R

    if d > 0 and r > 0:
        for j in range(j_start, order):
            xi, R = run(j + 1)
            if not exact:
                lo, hi = R.off[j + 1], R.off[j + 2]
                scale[j + 1] = max((float(np.max(np.abs(v.c[lo:hi]))) for v in xi if isinstance(v, FS)
                                    and hi > lo), default=0.0)
            corr = [_lin(Mi_rows[i], [xi[c] for c in rows]) for i in range(r)]
            for i, pvt in enumerate(pivots):
                if _is_zero(corr[i]):
                    continue
                c = corr[i]
                c_full = Rfull.wrap(c.p) if isinstance(c, QS) else Rfull.wrap(c.c)
                xs[pvt] = xs[pvt] - c_full
    if d > 0:
        xi, R = run(order)
        if not exact and order >= 2:
            lo, hi = R.off[order], R.off[order + 1]
            scale.setdefault(order, max((float(np.max(np.abs(v.c[lo:hi]))) for v in xi if isinstance(v, FS)),
                                        default=0.0))
    else:
        xi, R = [], Rfull
    # floating: zero the coefficients below tol * (size of the terms of that degree)
    if not exact and d > 0:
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
        xi = cleaned
        xs_clean = []
        for x in xs:
            if isinstance(x, FS):
                c = x.c.copy()
                c[np.abs(c) <= tols.zero * tols.noise_floor] = 0.0
                xs_clean.append(FS(Rfull, c))
            else:
                xs_clean.append(x)
        xs = xs_clean
    rest = [i for i in range(len(xi)) if i not in rows]
    g, g_rows = [], []
    for i in rest:
        if not _is_zero(xi[i]):
            g.append(_export(xi[i], R))
            g_rows.append(i)
    x_of_u = [_export(x, Rfull) for x in xs]
    return Reduction(mechanism=mech, rank=r, d=d, exact=exact, tol=tol, order=order, kernel=kernel,
                     free=tuple(free), pivots=tuple(pivots), rows=tuple(rows), x_of_u=x_of_u, g=g,
                     g_rows=tuple(g_rows), jacobian=Jf, singular_values=sv, residual=residual, q=qv,
                     tolerances=tols, _xs=xs, _ring=Rfull, _scale=dict(scale))


# --------------------------------------------------------------------------
# real germs {g = 0} in R^d
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class HalfBranch:
    """A real half-branch of a curve germ in ``u``-space (d <= 2 after elimination).

    Attributes
    ----------
    tangent : ndarray of shape (d,)
        Unit tangent ray (limit of the secant directions).
    smooth : bool
        The branch it belongs to is an analytic curve through 0 (no fractional Puiseux exponent).
    ramification : int
        ``Q``: the half-branch is ``u(tau)`` with ``s = +-tau^Q`` the coordinate along the tangent.
    coeffs : ndarray of shape (d, L)
        ``u(tau) = sum_k coeffs[:, k] tau^k`` (floats; correct for ``k < L``).
    """

    tangent: np.ndarray
    smooth: bool
    ramification: int
    coeffs: np.ndarray

    def point(self, s: float) -> np.ndarray:
        """The point ``u`` of the half-branch at parameter ``s > 0`` (``tau = s^(1/Q)``)."""
        tau = float(s) ** (1.0 / self.ramification)
        return self.coeffs @ (tau ** np.arange(self.coeffs.shape[1]))


@dataclass(frozen=True)
class ConeLine:
    """A line of the tangent-cone computation: direction and the best contact order of arcs along it.

    ``contact`` is the largest ``k`` found with an arc ``u(t) = t a + O(t^2)`` and
    ``g(u(t)) = O(t^k)``; ``None`` means at least ``order + 1`` (to the available order).
    The line belongs to ``K^i`` (seed eq. Ki) iff ``contact >= i + 1``.
    """

    direction: np.ndarray
    exact_direction: tuple | None
    contact: int | None


@dataclass(frozen=True)
class Germ:
    """Real germ at 0 of ``{g = 0}`` in ``R^d``.

    Attributes
    ----------
    local_dimension : int
        Real local dimension.
    half_branches : list of HalfBranch
        When ``local_dimension == 1``: every real half-branch; ``[]`` otherwise.
    type : {"isolated", "regular", "bifurcation", "cusp", "singular"}
    order : int
        Truncation order of the equations the answer rests on.
    min_order : int or None
        Lowest degree of a non-zero equation (``None``: all vanish to ``order``).
    cone_lines : list of ConeLine
        Candidate tangent lines with contact orders (``d >= 1`` with some non-zero equation).
    cone_order, cone_dimension : int
        The sequence ``K^1 ⊇ K^2 ⊇ ...`` of the germ (seed eqs. CqV, Ki) is stable from
        ``cone_order`` on, with this dimension.
    d : int
        Number of variables.
    sequence : list of (int, int or None) or None
        ``(i, dim K^i)`` when the germ computed it directly (``None`` entries: not decided).
    """

    local_dimension: int
    half_branches: list
    type: str
    order: int
    min_order: int | None
    cone_lines: list
    cone_order: int
    cone_dimension: int
    d: int
    sequence: list | None = None


def _as_dicts(equations: Sequence[Any], d: int, order: int, exact: bool) -> list[dict]:
    out = []
    for p in equations:
        dct = poly_dict(p, d)
        dd = {}
        for m, c in dct.items():
            if sum(m) > order:
                continue
            c = to_fmpq(c) if exact else float(c)
            if c != 0:
                dd[tuple(m)] = c
        if dd:
            out.append(dd)
    return out


def _clean(eqs: list[dict], tol: float) -> list[dict]:
    """Float equations: drop coefficients below ``tol`` times the largest of that equation."""
    out = []
    for e in eqs:
        vals = [abs(v) for v in e.values() if not isinstance(v, flint.fmpq)]
        if not vals:
            out.append(e)
            continue
        s = max(vals)
        f = {m: v for m, v in e.items() if abs(v) > tol * s}
        if f:
            out.append(f)
    return out


def germ(equations_in_u: Sequence[Any], d: int, order: int, exact: bool,
         tol: "float | Tolerances | None" = None) -> Germ:
    """Real local dimension, half-branches and type of ``{g = 0}`` at ``0 in R^d`` (module docstring, 3).

    Parameters
    ----------
    equations_in_u : sequence
        Power series in ``u_1..u_d`` known through total degree ``order``: ``fmpq_mpoly``
        (exact), :class:`pinlocal.rings.FPoly`, or ``{exponents: coefficient}`` dicts.
    d : int
    order : int
    exact : bool
        Coefficients are exact rationals (decisions exact where the tangent data are rational).
    tol : float or Tolerances, optional
        Relative zero tolerance for floating coefficients (default :data:`DEFAULT_TOL`); a
        :class:`~pinlocal.tolerances.Tolerances` sets every threshold of the germ algorithms.

    Returns
    -------
    Germ

    Raises
    ------
    UnsupportedError
        When the available order does not determine the answer (e.g. a multiple
        component not resolved through degree ``order``) or ``d >= 3`` with no linear
        equation left to eliminate.

    Examples
    --------
    >>> germ([{(0, 2): 1, (3, 0): -1}], 2, 6, exact=True).type      # y^2 = x^3
    'cusp'
    >>> germ([{(0, 2): 1, (2, 0): 1}], 2, 6, exact=True).local_dimension   # x^2 + y^2 = 0
    0
    """
    tols = Tolerances.coerce(tol)
    eqs = _as_dicts(equations_in_u, d, order, exact)
    if not exact:
        eqs = _clean(eqs, tols.zero)
    return _germ(eqs, d, order, exact, tols)


def _germ(eqs: list[dict], d: int, order: int, exact: bool, tols: Tolerances) -> Germ:
    """Dispatch on ``d`` and the lowest order ``m_min`` (module docstring, 3). eqs: ``{exponents: coeff}``."""
    if d == 0:
        return Germ(0, [], "isolated", order, None, [], 1, 0, 0)
    if not eqs:
        hb = []
        if d == 1:
            hb = [HalfBranch(np.array([1.0]), True, 1, np.array([[0.0, 1.0]])),
                  HalfBranch(np.array([-1.0]), True, 1, np.array([[0.0, -1.0]]))]
        return Germ(d, hb, "regular", order, None, [], 1, d, d)
    mins = [min(sum(m) for m in e) for e in eqs]
    m_min = min(mins)
    if m_min == 0:
        return Germ(0, [], "isolated", order, 0, [], 1, 0, d)    # 0 is not even a solution
    if m_min == 1:
        return _eliminate(eqs, d, order, exact, tols)
    if d == 1:
        return Germ(0, [], "isolated", order, m_min, [ConeLine(np.array([1.0]), (1,), m_min)], m_min, 0, 1)
    if d == 2:
        return _germ2(eqs, order, exact, tols, m_min)
    return _germ_high(eqs, d, order, m_min, tols)


def _form_evaluator(form: dict, d: int) -> Callable[[np.ndarray], np.ndarray]:
    E = np.array(list(form.keys()), dtype=float).reshape(-1, d)
    c = np.array([float(v) for v in form.values()])
    c = c / max(np.max(np.abs(c)), 1e-300)
    return lambda a: np.prod(np.asarray(a)[..., None, :] ** E, axis=-1) @ c


def _germ_high(eqs: list[dict], d: int, order: int, m_min: int, tols: Tolerances, starts: int = 60) -> Germ:
    """``d >= 3``, no linear terms: certify an isolated point from the lowest-order forms.

    If the lowest forms ``G_j`` (degree ``m_j``) of the equations with ``m_j <= i`` have no
    common real zero on the unit sphere, then ``max_j |g_j(u)| / |u|^(m_j) >= c > 0`` near 0,
    so ``0`` is isolated, and every arc has contact ``<= i`` (``K^i = {0}``).  The absence of a
    common zero is decided numerically: the minimum of ``sum_j G_j(a)^2`` (forms scaled to unit
    largest coefficient) over the sphere, from ``starts`` seeded random starts, must exceed
    ``tols.isolated``.
    Otherwise the germ is not decided here (UnsupportedError).
    """
    from scipy.optimize import least_squares
    forms = []
    for e in eqs:
        mj = min(sum(mm) for mm in e)
        f = {mm: c for mm, c in e.items() if sum(mm) == mj}
        forms.append((mj, _form_evaluator(f, d), _form_gradient(f, d)))
    rng = np.random.default_rng(12345)
    X0 = rng.normal(size=(starts, d))
    for i in sorted({mj for mj, _, _ in forms}):
        active = [(f, g) for mj, f, g in forms if mj <= i]

        def res(x, active=active):
            return np.concatenate([[f(x) for f, _ in active], [(x @ x - 1) / 2]])

        def jac(x, active=active):
            return np.vstack([np.array([g(x) for _, g in active]), x[None, :]])

        best = np.inf
        for x0 in X0:
            sol = least_squares(res, x0 / np.linalg.norm(x0), jac=jac, xtol=1e-14, ftol=1e-14, gtol=1e-14)
            nrm = np.linalg.norm(sol.x)
            if not nrm > 1e-12:
                continue
            a = sol.x / nrm
            best = min(best, float(np.sum([f(a) ** 2 for f, _ in active])))
            if best < 1e-10:
                break
        if best > tols.isolated:
            seq = [(k, d) for k in range(1, m_min)] + [(k, None) for k in range(m_min, i)] + [(i, 0)]
            return Germ(0, [], "isolated", order, m_min, [], i, 0, d, sequence=seq)
    return _germ_high_curves(eqs, forms, d, order, m_min, tols)


def _form_gradient(form: dict, d: int) -> Callable[[np.ndarray], np.ndarray]:
    E = np.array(list(form.keys()), dtype=float).reshape(-1, d)
    c = np.array([float(v) for v in form.values()])
    c = c / max(np.max(np.abs(c)), 1e-300)

    def grad(a: np.ndarray) -> np.ndarray:
        out = np.zeros(d)
        for k in range(d):
            Ek = E.copy()
            coef = Ek[:, k].copy()
            Ek[:, k] = np.maximum(Ek[:, k] - 1, 0)
            out[k] = (np.prod(a[None, :] ** Ek, axis=-1) * coef) @ c
        return out
    return grad


def _germ_high_curves(eqs: list[dict], forms: list, d: int, order: int, m_min: int, tols: Tolerances,
                      starts: int = 80) -> Germ:
    """``d >= 3``: curve germs whose tangent directions are non-degenerate common zeros of the lowest forms.

    Every real half-branch is tangent to a common real zero ``a`` of all lowest-order forms
    ``G_j``.  These are searched on the unit sphere (seeded multi-start least squares; a
    numerical search, not a certificate of completeness).  At a zero where the ``G_j``
    restricted to the tangent space of the sphere have rank ``d - 1``, the weighted blow-up
    ``u = t (a + T w)``, ``G_j(a + T w) + O(t) = 0`` has by the implicit function theorem exactly
    one analytic solution ``w(t)``: one smooth curve through 0 tangent to ``a`` (half-branches
    ``t > 0`` and ``t < 0``), computed as a series and checked against all equations to the
    available order.  A degenerate zero raises UnsupportedError.
    """
    from scipy.optimize import least_squares
    low = []
    for e in eqs:
        mj = min(sum(mm) for mm in e)
        f = {mm: c for mm, c in e.items() if sum(mm) == mj}
        low.append((mj, _form_evaluator(f, d), _form_gradient(f, d)))

    def res(x):
        a = x / np.linalg.norm(x)
        return np.array([f(a) for _, f, _ in low])

    def polish(a: np.ndarray) -> np.ndarray:
        """Newton on d-1 well-conditioned lowest forms and |a| = 1 (quadratic at a non-degenerate zero)."""
        for _ in range(30):
            T = np.linalg.svd(a[None, :])[2][1:].T
            Jg = np.array([g(a) @ T for _, _, g in low])
            if numerical_rank(Jg, tols.degenerate) < d - 1:
                raise UnsupportedError(f"real germ in {d} kernel coordinates: a tangent direction of the "
                                       "bifurcation equations is a degenerate common zero of their lowest "
                                       "forms; not decided")
            sel = _pivots(Jg.T, d - 1, exact=False)
            A = np.vstack([np.array([low[i][2](a) for i in sel]), a[None, :]])
            r = np.concatenate([[low[i][1](a) for i in sel], [(a @ a - 1) / 2]])
            step = np.linalg.solve(A, r)
            a = a - step
            if np.linalg.norm(step) < 1e-15:
                break
        return a / np.linalg.norm(a)

    rng = np.random.default_rng(2024)
    zeros: list[np.ndarray] = []
    def res2(x):
        return np.concatenate([[f(x) for _, f, _ in low], [(x @ x - 1) / 2]])

    def jac2(x):
        return np.vstack([np.array([g(x) for _, _, g in low]), x[None, :]])

    for x0 in rng.normal(size=(starts, d)):
        x0 = x0 / np.linalg.norm(x0)
        sol = least_squares(res2, x0, jac=jac2, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if not np.linalg.norm(sol.x) > 1e-12 or float(np.sum(res(sol.x) ** 2)) > tols.isolated:
            continue
        a0 = sol.x / np.linalg.norm(sol.x)
        if any(min(np.linalg.norm(a0 - z), np.linalg.norm(a0 + z)) < 1e-4 for z in zeros):
            continue
        a = polish(a0)
        if np.max(np.abs(res(a))) > 1e-12:
            raise UnsupportedError(f"real germ in {d} kernel coordinates: the lowest forms nearly vanish at a "
                                   "direction that is not a common zero; not decided")
        if not any(min(np.linalg.norm(a - z), np.linalg.norm(a + z)) < 1e-6 for z in zeros):
            zeros.append(a)
    ms = [mj for mj, _, _ in low]
    m_max = max(ms)
    halves: list[HalfBranch] = []
    lines: list[ConeLine] = []
    for a in zeros:
        T = np.linalg.svd(a[None, :])[2][1:].T                  # (d, d-1) basis of a^perp
        Jg = np.array([g(a) @ T for _, _, g in low])            # (m, d-1)
        if numerical_rank(Jg, tols.degenerate) < d - 1:
            raise UnsupportedError(f"real germ in {d} kernel coordinates: a tangent direction of the bifurcation "
                                   "equations is a degenerate common zero of their lowest forms; not decided")
        sel = _pivots(Jg.T, d - 1, exact=False)
        Minv = np.linalg.inv(Jg[sel])
        Lw = max(order + 1 - max(ms[i] for i in sel), 1)
        L = Lw + 1
        w = np.zeros((d - 1, L))
        for _ in range(Lw + 1):
            u = np.zeros((d, L + m_max))
            u[:, 1:L + 1] = (a[:, None] * np.eye(1, L, 0) + T @ w)[:, :L]
            F = []
            for i in sel:
                val, _ = _eval_along(eqs[i], u, L + ms[i])
                F.append(val[ms[i]:ms[i] + L] / _form_scale(eqs[i], ms[i]))
            F = np.array(F)
            step = Minv @ F
            step[:, Lw:] = 0.0
            w = w - step
        u = np.zeros((d, Lw + 1))
        u[:, 1:] = (a[:, None] * np.eye(1, Lw, 0) + T @ w[:, :Lw])
        ct = _contact(eqs, u, min(order + 1, Lw + m_min), tols)
        lines.append(ConeLine(a.copy(), None, ct))
        if ct is None:
            sgn = (-1.0) ** np.arange(u.shape[1])
            halves.append(HalfBranch(a.copy(), True, 1, u.copy()))
            halves.append(HalfBranch(-a, True, 1, u * sgn))
    finite = [ln.contact for ln in lines if ln.contact is not None]
    cone_order = max([m_max] + finite)
    seq = [(k, d) for k in range(1, m_min)] + [(k, None) for k in range(m_min, m_max)]
    seq += [(k, int(any(ln.contact is None or ln.contact >= k + 1 for ln in lines)))
            for k in range(m_max, cone_order + 1)]
    nb = len(halves) // 2
    typ = "isolated" if nb == 0 else ("regular" if nb == 1 else "bifurcation")
    return Germ(1 if nb else 0, halves, typ, order, m_min, lines, cone_order, 1 if nb else 0, d, sequence=seq)


def _form_scale(e: dict, m: int) -> float:
    return max(abs(float(c)) for mm, c in e.items() if sum(mm) == m)


# ---------------------------------------------------------------- elimination of linear equations

def _eliminate(eqs: list[dict], d: int, order: int, exact: bool, tols: Tolerances) -> Germ:
    """Equations with non-zero linear parts: solve them for as many coordinates (IFT), recurse."""
    lin = [[e.get(tuple(1 if k == i else 0 for k in range(d)), 0) for i in range(d)] for e in eqs]
    if exact:
        A = flint.fmpq_mat([[to_fmpq(v) for v in row] for row in lin])
        rows = _rref_pivots(A.transpose())
        piv = _rref_pivots(flint.fmpq_mat([lin[i] for i in rows]))
    else:
        Af = np.array(lin, dtype=float)
        rk = numerical_rank(Af, tols.rank)
        rows = _pivots(Af.T, rk, exact=False)
        piv = _pivots(Af[rows], rk, exact=False)
    rho = len(rows)
    free = [i for i in range(d) if i not in piv]
    d2 = d - rho
    if d2 == 0:      # every coordinate is eliminated: the linear parts alone make 0 isolated
        return Germ(0, [], "isolated", order, 1, [], 1, 0, d, sequence=[(1, 0)])
    R = QSeriesRing(d2, order) if exact else FSeriesRing(d2, order)
    if exact:
        Mi = flint.fmpq_mat([[to_fmpq(lin[a][b]) for b in piv] for a in rows]).inv()
        Mi = [[Mi[i, k] for k in range(rho)] for i in range(rho)]
    else:
        Mi = np.linalg.inv(np.array([[lin[a][b] for b in piv] for a in rows], dtype=float)).tolist()
    us: list[Any] = [0] * d
    for k, f in enumerate(free):
        us[f] = R.var(k)
    for _ in range(order):
        vals = [_compose_terms(eqs[a], us, R) for a in rows]
        corr = [_lin(Mi[i], vals) for i in range(rho)]
        if all(_is_zero(c) for c in corr):
            break
        for i, p in enumerate(piv):
            us[p] = us[p] - corr[i] if not _is_zero(corr[i]) else us[p]
    rest = [_compose_terms(eqs[a], us, R) for a in range(len(eqs)) if a not in rows]
    sub = _as_dicts([_export(v, R) for v in rest if not _is_zero(v)], d2, order, exact)
    if not exact:
        sub = _clean(sub, tols.zero)
    inner = _germ(sub, d2, order, exact, tols)
    # map back through v -> u(v)
    C, E = _float_coeff_matrix(us, R, d)
    lin_map = np.zeros((d, d2))
    for k in range(d2):
        e = tuple(1 if i == k else 0 for i in range(d2))
        idx = [tuple(r) for r in E.tolist()].index(e) if d2 else None
        lin_map[:, k] = C[:, idx]
    hbs = []
    for h in inner.half_branches:
        co = _compose_float_series(C, E, h.coeffs)
        t = lin_map @ h.tangent
        hbs.append(HalfBranch(t / np.linalg.norm(t), h.smooth, h.ramification, co))
    lines = []
    for ln in inner.cone_lines:
        v = lin_map @ ln.direction
        lines.append(ConeLine(v / np.linalg.norm(v), None, ln.contact))
    return Germ(inner.local_dimension, hbs, inner.type, order, inner.min_order, lines,
                inner.cone_order, inner.cone_dimension, d)


def _series_mul(a: np.ndarray, b: np.ndarray, L: int) -> np.ndarray:
    return np.convolve(a, b)[:L]


def _compose_float_series(C: np.ndarray, E: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``sum_m C[:, m] v(tau)^E[m]`` for series ``v`` of shape ``(d2, L)``; shape ``(d, L)``."""
    L = v.shape[1]
    out = np.zeros((C.shape[0], L))
    for m, e in enumerate(E.tolist()):
        t = np.zeros(L)
        t[0] = 1.0
        for i, k in enumerate(e):
            for _ in range(k):
                t = _series_mul(t, v[i], L)
        out += np.outer(C[:, m], t)
    return out


# ---------------------------------------------------------------- two unknowns: real Newton-Puiseux

class _Undetermined(Exception):
    pass


def _eval_form(form: dict, v: tuple) -> Any:
    acc: Any = 0
    for (i, j), c in form.items():
        acc = acc + c * (v[0] ** i) * (v[1] ** j)
    return acc


def _linear_subst(F: dict, M: tuple) -> dict:
    """``F(M (s, y))`` for the 2x2 matrix ``M = ((a, b), (c, e))``: ``u1 = a s + b y``, ``u2 = c s + e y``."""
    (a, b), (c, e) = M
    out: dict = {}

    def binom_terms(p, q, k):
        # (p s + q y)^k as {(i, j): coeff}
        return {(k - t, t): comb(k, t) * p ** (k - t) * q ** t for t in range(k + 1)}

    for (i, j), coef in F.items():
        A = binom_terms(a, b, i)
        B = binom_terms(c, e, j)
        for (i1, j1), c1 in A.items():
            if c1 == 0:
                continue
            for (i2, j2), c2 in B.items():
                if c2 == 0:
                    continue
                key = (i1 + i2, j1 + j2)
                out[key] = out.get(key, 0) + coef * c1 * c2
    return {k: v for k, v in out.items() if v != 0}


def _zero_filter(F: dict, exact: bool, tols: Tolerances) -> dict:
    """Drop zero coefficients of ``F`` (floats: ``<= tols.puiseux_zero`` times the largest)."""
    if exact:
        return {k: v for k, v in F.items() if v != 0}
    if not F:
        return F
    s = max(abs(v) for v in F.values())
    return {k: v for k, v in F.items() if abs(v) > tols.puiseux_zero * s}


def _edge_roots(coeffs: list, exact: bool, tols: Tolerances) -> list[tuple[Any, int, bool]]:
    """Non-zero real roots of ``sum coeffs[k] c^k`` with multiplicities: ``[(root, mult, root_is_exact)]``."""
    out = []
    if exact and all(isinstance(c, (flint.fmpq, int)) for c in coeffs):
        P = flint.fmpq_poly([to_fmpq(c) for c in coeffs])
        _, facs = P.factor()
        for f, mlt in facs:
            deg = f.degree()
            if deg == 1:
                root = -f[0] / f[1]
                if root != 0:
                    out.append((root, int(mlt), True))
            elif deg > 1:
                cs = [float(f[k]) for k in range(deg, -1, -1)]
                for z in np.roots(cs):
                    if abs(z.imag) <= tols.real_part_algebraic * max(1.0, abs(z)) and abs(z) > 0:
                        out.append((float(z.real), int(mlt), False))
        return out
    cs = [float(c) for c in coeffs][::-1]
    while cs and cs[0] == 0:
        cs.pop(0)
    if len(cs) <= 1:
        return []
    zs = list(np.roots(cs))
    clusters: list[list] = []
    for z in zs:
        for cl in clusters:
            if abs(z - cl[0]) <= tols.root_cluster * max(1.0, abs(cl[0])):
                cl.append(z)
                break
        else:
            clusters.append([z])
    for cl in clusters:
        z = np.mean(cl)
        if abs(z.imag) <= tols.real_part * max(1.0, abs(z)) and abs(z) > 1e-12:
            out.append((float(z.real), len(cl), False))
    return out


@dataclass
class _Node:
    chain: list            # [(q, p, c, c_exact)]
    kind: str              # "prefix" | "terminal"
    F: dict | None = None
    N: int = 0
    tail_zero: bool = False


def _puiseux(F: dict, N: int, chain: list, exact: bool, out: list, prefixes: list, tols: Tolerances) -> None:
    """Real Newton-Puiseux from the current level (``F`` known for t-exponent ``< N``; level 1: degree ``< N``)."""
    F = _zero_filter(F, exact, tols)
    if all(q == 1 for q, *_ in chain):
        prefixes.append(list(chain))
    if not F:
        raise _Undetermined("an equation vanishes identically along a Puiseux branch to the available order")
    j0 = min(j for (i, j) in F if i == 0) if any(i == 0 for (i, j) in F) else None
    if j0 is None:
        raise _Undetermined("Newton polygon not determined")
    cur = (0, j0)
    while cur[1] > 0:
        ic, jc = cur
        cands = [(i, j) for (i, j) in F if j < jc]
        if not cands:
            if jc == 1:
                out.append(_Node(list(chain), "terminal", F, N - ic, tail_zero=True))
                return
            raise _Undetermined(f"a root of multiplicity {jc} is not separated at the available order")
        gam = min(Fraction(i - ic, jc - j) for (i, j) in cands)
        w = ic + gam * jc
        if not (w < N):
            if jc == 1:
                out.append(_Node(list(chain), "terminal", F, N - ic, tail_zero=True))
                return
            raise _Undetermined(f"Newton polygon edge not determined at the available order (multiplicity {jc})")
        edge = sorted([(i, j) for (i, j) in F if i + gam * j == w] + [cur], key=lambda t: t[1])
        edge = sorted(set(edge), key=lambda t: t[1])
        jend = edge[0][1]
        coeffs = [0] * (jc - jend + 1)
        for (i, j) in edge:
            coeffs[j - jend] = F[(i, j)]
        p, q = gam.numerator, gam.denominator
        for c, mult, c_exact in _edge_roots(coeffs, exact, tols):
            ex = exact and c_exact
            F1: dict = {}
            N1 = q * N - int(q * w)
            base = int(q * w)
            for (i, j), a in F.items():
                e = q * i + p * j - base
                if e >= N1:
                    continue
                av = a if ex else float(a)
                cv = c if ex else float(c)
                for k in range(j + 1):
                    val = av * comb(j, k) * cv ** (j - k)
                    F1[(e, k)] = F1.get((e, k), 0) + val
            F1 = {k: v for k, v in F1.items() if k[0] < N1}
            if not ex:
                F1 = {k: float(v) for k, v in F1.items()}
            F1.pop((0, 0), None)      # P(c) = 0
            newchain = chain + [(q, p, c, ex)]
            if mult == 1:
                out.append(_Node(newchain, "terminal", _zero_filter(F1, ex, tols), N1))
                if q == 1:
                    prefixes.append(list(newchain))
            else:
                _puiseux(F1, N1, newchain, ex, out, prefixes, tols)
        cur = edge[0]


def _simple_root_series(F: dict, N: int, tail_zero: bool) -> np.ndarray:
    """Float series ``y(tau)``, ``y(0) = 0``, of the simple root of ``F`` (length ``max(N, 1)``)."""
    L = max(int(N), 1)
    y = np.zeros(L)
    if tail_zero or not F:
        return y
    a = float(F.get((0, 1), 0.0))
    if a == 0:
        return y
    items = [(i, j, float(v)) for (i, j), v in F.items()]
    for _ in range(L + 1):
        val = np.zeros(L)
        pw = [np.eye(1, L, 0).ravel()]
        maxj = max(j for _, j, _ in items)
        for _k in range(maxj):
            pw.append(_series_mul(pw[-1], y, L))
        for i, j, v in items:
            if i < L:
                val[i:] += v * pw[j][:L - i]
        y = y - val / a
    return y


def _branch_series(node: _Node, sigma: int, M: np.ndarray) -> tuple[np.ndarray, int, int]:
    """``u(tau)`` of a terminal chain: coefficient array ``(2, L)``, ramification ``Q``, valid length ``L``."""
    chain = node.chain
    y_last = _simple_root_series(node.F or {}, node.N, node.tail_zero)
    Lmax = node.N
    qs = [q for q, *_ in chain]
    Q = int(np.prod(qs)) if qs else 1
    E = [int(np.prod(qs[l + 1:])) if l + 1 < len(qs) else 1 for l in range(len(qs))]
    Y = y_last
    prec = Lmax
    for l in range(len(chain) - 1, -1, -1):
        q, p, c, _ = chain[l]
        sh = E[l] * p
        L2 = prec + sh
        Z = np.zeros(L2)
        Z[sh] += float(c)
        Z[sh:sh + len(Y)] += Y[:L2 - sh]
        Y, prec = Z, L2
    L = max(prec, Q + 1)
    s = np.zeros(L)
    s[Q] = sigma
    y = np.zeros(L)
    y[:min(L, len(Y))] = Y[:L]
    u = M @ np.vstack([s, y])
    return u, Q, prec


def _eval_along(eq: dict, u: np.ndarray, L: int) -> tuple[np.ndarray, np.ndarray]:
    """Series of ``eq(u(tau))`` and of the same with absolute values (cancellation bound), length ``L``."""
    u = u[:, :L]
    if u.shape[1] < L:
        u = np.hstack([u, np.zeros((u.shape[0], L - u.shape[1]))])
    ua = np.abs(u)
    pw, pwa = {}, {}

    def P(i, k, absv):
        store, base = (pwa, ua) if absv else (pw, u)
        if (i, k) not in store:
            if k == 0:
                store[(i, k)] = np.eye(1, L, 0).ravel()
            else:
                store[(i, k)] = _series_mul(P(i, k - 1, absv), base[i], L)
        return store[(i, k)]

    val = np.zeros(L)
    bnd = np.zeros(L)
    for mon, c in eq.items():
        t = np.eye(1, L, 0).ravel()
        ta = t.copy()
        for i, k in enumerate(mon):
            if k:
                t = _series_mul(t, P(i, k, False), L)
                ta = _series_mul(ta, P(i, k, True), L)
        val += float(c) * t
        bnd += abs(float(c)) * ta
    return val, bnd


def _contact(eqs: list[dict], u: np.ndarray, L: int, tols: Tolerances) -> int | None:
    """Smallest ``k`` with a non-zero ``tau^k`` coefficient of some equation along ``u(tau)``; ``None``: none below ``L``."""
    best = None
    for e in eqs:
        val, bnd = _eval_along(e, u, L)
        nz = [k for k in range(L) if abs(val[k]) > tols.membership * max(bnd[k], 1e-300)]
        if nz:
            best = nz[0] if best is None else min(best, nz[0])
    return best


def _exact_contact(eqs: list[dict], M: tuple, chain: list, K: int) -> int | None:
    """Exact contact of the polynomial arc ``y = sum c_l s^(P_l)`` (rational prefix) with all equations."""
    ctx = flint.fmpq_mpoly_ctx.get(("s",), "deglex")
    s = ctx.gens()[0]
    y = ctx.constant(0)
    P = 0
    for q, p, c, _ in chain:
        P += p
        y = y + to_fmpq(c) * s ** P
    (a, b), (c2, e2) = M
    u1 = s * a + y * b
    u2 = s * c2 + y * e2
    best = None
    for eq in eqs:
        acc = ctx.constant(0)
        for (i, j), cf in eq.items():
            acc = acc + (u1 ** i) * (u2 ** j) * cf
        ords = [m[0] for m, v in acc.terms() if m[0] <= K]
        if ords:
            o = min(ords)
            best = o if best is None else min(best, o)
    return best


def _germ2(eqs: list[dict], order: int, exact: bool, tols: Tolerances, m_min: int) -> Germ:
    """Two unknowns: try each equation (lowest order first) as the one whose real Puiseux branches are followed."""
    cands = sorted(range(len(eqs)), key=lambda k: (min(sum(m) for m in eqs[k]), len(eqs[k])))
    reasons = []
    for k in cands:
        try:
            return _germ2_with(eqs, k, order, exact, tols, m_min)
        except _Undetermined as exc:
            reasons.append(str(exc))
    if len(eqs) > 1:
        # a generic combination of all equations may be reduced where each one is not
        for lam in ([1, 2, 3, 5, 7, 11, 13, 17], [1, -3, 4, -7, 9, -2, 5, 8]):
            combo: dict = {}
            for e, c in zip(eqs, lam * (len(eqs) // len(lam) + 1)):
                for mm, v in e.items():
                    combo[mm] = combo.get(mm, 0) + v * c
            combo = {mm: v for mm, v in combo.items() if v != 0}
            if not combo:
                continue
            try:
                return _germ2_with(eqs + [combo], len(eqs), order, exact, tols, m_min)
            except _Undetermined as exc:
                reasons.append(str(exc))
    raise UnsupportedError("germ not determined at order %d: %s" % (order, reasons[0] if reasons else "?"))


def _germ2_with(eqs: list[dict], k: int, order: int, exact: bool, tols: Tolerances, m_min: int) -> Germ:
    """Two unknowns, following the real Puiseux half-branches of equation ``k`` (Walker, IV.3).

    eqs: ``{(i, j): coeff}``; the half-branches of ``eqs[k]`` are checked against all others
    (``tols.membership``); returns the :class:`Germ` with its tangent-cone lines.  Raises
    ``_Undetermined`` when this equation does not decide at ``order``.
    """
    G = eqs[k]
    m = min(sum(mm) for mm in G)
    low = {mm: c for mm, c in G.items() if sum(mm) == m}
    best, bv = None, -1.0
    for v in [(0, 1), (1, 0), (1, 1), (1, -1), (1, 2), (2, 1), (1, -2), (2, -1), (1, 3), (3, 1), (2, 3), (3, -2)]:
        val = _eval_form(low, v)
        if val == 0:
            continue
        score = abs(float(val)) / (float(v[0] ** 2 + v[1] ** 2) ** (m / 2))
        if score > bv:
            best, bv = v, score
    if best is None:
        raise _Undetermined("no non-tangent direction found")
    v1, v2 = best
    Mq = ((v2, v1), (-v1, v2))            # u = Mq (s, y): y axis along (v1, v2), s axis along (v2, -v1)
    if exact:
        Mq = tuple(tuple(flint.fmpq(z) for z in row) for row in Mq)
    Mf = np.array([[float(z) for z in row] for row in Mq])
    F = _zero_filter(_linear_subst(G, Mq), exact, tols)
    halves: list[HalfBranch] = []
    lines: dict = {}
    others = [e for i, e in enumerate(eqs) if i != k]
    all_eqs = eqs
    prefixes_plus: list = []
    for sigma in (1, -1):
        Fs = {(i, j): c * (sigma ** i) for (i, j), c in F.items()}
        out: list[_Node] = []
        prefixes: list = []
        _puiseux(Fs, order + 1, [], exact, out, prefixes, tols)
        if sigma == 1:
            prefixes_plus = prefixes
        for node in out:
            u, Q, L = _branch_series(node, sigma, Mf)
            Lchk = min(L, Q * (order + 1))
            if others and _contact(others, u, Lchk, tols) is not None:
                continue
            lead = None
            for kk in range(u.shape[1]):
                if np.linalg.norm(u[:, kk]) > 1e-14 * max(1.0, np.max(np.abs(u))):
                    lead = u[:, kk]
                    break
            t = lead / np.linalg.norm(lead)
            halves.append(HalfBranch(t, Q == 1, Q, u[:, :max(L, 2)]))
    # ---- tangent-cone lines from the integer-exponent real prefixes (sigma = +1 tree)
    s_axis_tangent = (m, 0) not in F           # the s axis is a root line of the lowest form
    for chain in prefixes_plus:
        if not chain and not s_axis_tangent:
            continue
        if chain and chain[0][1] == chain[0][0]:      # first slope 1: tangent y = c s
            key_dir = (1, chain[0][2])
        else:
            key_dir = (1, 0)
        if chain and all(ex for *_, ex in chain) and exact:
            ct = _exact_contact(all_eqs, Mq, chain, order)
        else:
            y = np.zeros(order + 2)
            P = 0
            for q, p, c, _ in chain:
                P += p
                if P < len(y):
                    y[P] += float(c)
            s = np.zeros(order + 2)
            s[1] = 1.0
            ct = _contact(all_eqs, Mf @ np.vstack([s, y]), order + 1, tols)
        kd = (key_dir[0], (key_dir[1] if exact and isinstance(key_dir[1], flint.fmpq) else round(float(key_dir[1]), 9)))
        prev = lines.get(kd, ("unset",))
        if prev == ("unset",):
            lines[kd] = ct
        else:
            lines[kd] = None if (prev is None or ct is None) else max(prev, ct)
    # a line (1, 0) tangent to roots of slope > 1 is reached by the empty prefix, already included
    # smooth branches found: their lines have infinite contact
    cone_lines = []
    for (a0, c), ct in lines.items():
        direction = Mf @ np.array([1.0, float(c)])
        direction = direction / np.linalg.norm(direction)
        exd = None
        if exact and isinstance(c, flint.fmpq) or (exact and c == 0):
            cq = to_fmpq(c) if not isinstance(c, flint.fmpq) else c
            exd = (Mq[0][0] + Mq[0][1] * cq, Mq[1][0] + Mq[1][1] * cq)
        cone_lines.append(ConeLine(direction, exd, ct))
    # a verified smooth half-branch is itself an arc of infinite contact (to the available order)
    for h in halves:
        if not h.smooth:
            continue
        for i, ln in enumerate(cone_lines):
            if abs(abs(float(h.tangent @ ln.direction)) - 1) < tols.membership:
                cone_lines[i] = ConeLine(ln.direction, ln.exact_direction, None)
                break
        else:
            cone_lines.append(ConeLine(h.tangent.copy(), None, None))
    finite = [ln.contact for ln in cone_lines if ln.contact is not None]
    cone_order = max([m_min] + finite)
    cone_dim = 1 if any(ln.contact is None for ln in cone_lines) else 0
    # ---- classification
    nh = len(halves)
    if nh == 0:
        typ, dim = "isolated", 0
    else:
        dim = 1
        if nh % 2:
            raise _Undetermined("odd number of real half-branches")
        nb = nh // 2
        if all(h.smooth for h in halves):
            typ = "regular" if nb == 1 else "bifurcation"
        elif nb == 1:
            typ = "cusp"
        else:
            typ = "singular"
    if dim == 0:
        halves = []
    return Germ(dim, halves, typ, order, m_min, cone_lines, cone_order, cone_dim, 2)
