"""Truncated power series in the kernel coordinates ``u = (u_1..u_d)`` (total degree ``<= K``).

:class:`QSeriesRing` (exact, ``fmpq_mpoly`` with a grading variable ``t``: ``u_i -> t u_i``, products
reduced mod ``t^(K+1)``) and :class:`FSeriesRing` (floats, one coefficient vector over the graded
monomials, products through a precomputed index table).  Both follow the ring protocol of
:mod:`pinlocal.rings` (``constant``, ``zero``, ``variables``) so the engine
(:func:`pinlocal.expansion.expand`) runs on them; ``variables`` are the joint series ``x_j(u)``.

Also the conversions shared by the local algorithms: :func:`poly_dict` (any polynomial type ->
``{exponents: coefficient}``), :func:`export` (series -> ``fmpq_mpoly`` / :class:`FPoly` in ``u``),
:func:`compose_terms` (substitution of series), :func:`is_zero`, :func:`linear_combination`.
"""
from __future__ import annotations

from functools import lru_cache
from itertools import combinations_with_replacement
from typing import Any, Sequence

import flint
import numpy as np

from .exact import to_fmpq
from ..errors import ModelError
from .floating import FPoly, monomials

__all__ = ["QSeriesRing", "QS", "FSeriesRing", "FS", "SeriesOps", "graded_monomials", "poly_dict", "export",
           "compose_terms", "is_zero", "linear_combination", "float_coeff_matrix", "series_ring"]


# --------------------------------------------------------------------------
# exact
# --------------------------------------------------------------------------

class QSeriesRing:
    """Exact truncated series in ``d`` variables, total degree ``<= K``.

    Products: with ``d <= 2`` the full ``fmpq_mpoly`` product reduced mod ``t^(K+1)`` (few terms:
    one flint call each is cheapest); with ``d >= 3`` the truncated product
    ``sum_{i + j <= K} a_i b_j`` of the homogeneous parts (:meth:`QS.parts`), which forms only the
    needed degrees (the full product has ``O(C(2K + d, d))`` terms against ``O(C(K + d, d))``
    kept; 10x faster at ``d = 6, K = 3``).
    """

    exact = True
    GRADED_FROM = 3      # d from which products go through the homogeneous parts (measured crossover)

    def __init__(self, d: int, K: int, joint_series: Sequence[Any] | None = None):
        self.d, self.K = d, K
        self.ctx = flint.fmpq_mpoly_ctx.get(("t",) + tuple(f"u{i + 1}" for i in range(d)), "deglex")
        g = self.ctx.gens()
        self.t, self.u = g[0], g[1:]
        self.T = self.t ** (K + 1)
        self.uctx = flint.fmpq_mpoly_ctx.get(tuple(f"u{i + 1}" for i in range(d)) or ("u1",), "deglex")
        self._joint = list(joint_series) if joint_series is not None else None
        self.graded = d >= self.GRADED_FROM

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
    """Element of :class:`QSeriesRing`: ``p`` an ``fmpq_mpoly`` in ``t, u`` (``t``-degree = ``u``-degree)."""

    __slots__ = ("R", "p", "_parts")

    def __init__(self, R: QSeriesRing, p: flint.fmpq_mpoly, parts: dict | None = None):
        self.R, self.p, self._parts = R, p, parts

    def parts(self) -> dict:
        """``{k: homogeneous part of degree k}`` (non-zero parts only; computed once, the element is immutable)."""
        if self._parts is None:
            groups: dict = {}
            for mon, c in self.p.to_dict().items():
                groups.setdefault(mon[0], {})[mon] = c
            ctx = self.R.ctx
            self._parts = {k: ctx.from_dict(g) for k, g in groups.items()}
        return self._parts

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
            R = self.R
            if not R.graded:
                return QS(R, (self.p * o.p) % R.T)
            return _truncated_product(self, o)
        if o == 0:
            return 0
        return QS(self.R, self.p * o)

    __rmul__ = __mul__

    def is_zero(self) -> bool:
        return self.p.is_zero()


def _truncated_product(a: QS, b: QS) -> QS:
    """``a b`` through degree ``K`` from the homogeneous parts: only products ``a_i b_j``, ``i + j <= K``."""
    R = a.R
    K = R.K
    out: dict = {}
    B = sorted(b.parts().items())
    for i, ai in a.parts().items():
        for j, bj in B:
            if i + j > K:
                break
            pr = ai * bj
            m = i + j
            out[m] = out[m] + pr if m in out else pr
    out = {m: v for m, v in out.items() if not v.is_zero()}
    total = R.ctx.constant(0)
    for v in out.values():
        total = total + v
    return QS(R, total, out)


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


class SeriesOps:
    """The verbs of :class:`pinlocal.rings.ops.PolyOps` on the elements of a series ring (``QS`` / ``FS``).

    Products are the ring's own truncated products; numbers (the constants the engine leaves
    as ``fmpq`` / ``float``) are elements too.  Used by the Schur complement in the kernel
    coordinates (:func:`pinlocal.strata.schur_in_u`).
    """

    def __init__(self, R: "QSeriesRing | FSeriesRing"):
        self.R = R
        self.exact = R.exact

    def zero(self) -> Any:
        return 0

    def is_zero(self, p: Any) -> bool:
        return is_zero(p)

    def scale(self, p: Any, c: Any) -> Any:
        return p * (c if self.exact else float(c))

    def mul(self, a: Any, b: Any) -> Any:
        return a * b

    def without_constant(self, p: Any) -> Any:
        """``p`` minus its constant term."""
        if isinstance(p, QS):
            const = p.p(*([0] * (self.R.d + 1)))
            return QS(self.R, p.p - const) if const != 0 else p
        if isinstance(p, FS):
            if p.c[0] == 0.0:
                return p
            c = p.c.copy()
            c[0] = 0.0
            return FS(p.R, c)
        return 0


# --------------------------------------------------------------------------
# shared helpers of the local algorithms
# --------------------------------------------------------------------------

def series_ring(d: int, K: int, exact: bool) -> "QSeriesRing | FSeriesRing":
    """The truncated-series ring in ``d`` variables of degree ``K`` (exact or floating)."""
    return QSeriesRing(d, K) if exact else FSeriesRing(d, K)


def is_zero(v: Any) -> bool:
    """Whether a series element, polynomial or number is zero (exactly: floats compare with 0).

    >>> is_zero(0), is_zero(QSeriesRing(1, 2).var(0) * 0), is_zero(FSeriesRing(1, 2).var(0))
    (True, True, False)
    """
    if isinstance(v, QS):
        return v.p.is_zero()
    if isinstance(v, FS):
        return not np.any(v.c)
    if isinstance(v, flint.fmpq_mpoly):
        return v.is_zero()
    if isinstance(v, FPoly):
        return not any(np.any(c) for c in v.c.values())
    return v == 0


def linear_combination(coeffs: Sequence[Any], items: Sequence[Any]) -> Any:
    """``sum_i coeffs[i] * items[i]``, skipping zero coefficients and zero numbers (0 if empty)."""
    acc: Any = 0
    for a, b in zip(coeffs, items):
        if a != 0 and not (isinstance(b, (int, float, flint.fmpq)) and b == 0):
            acc = acc + b * a
    return acc


def float_coeff_matrix(xs: list, R: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Series ``xs`` (``n`` elements of ``R``) as a float matrix ``(n, N)`` over the graded monomials ``E``."""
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


def export(s: Any, R: Any) -> Any:
    """A series of ``R`` as a polynomial in ``u``: ``fmpq_mpoly`` in ``u1..ud`` (exact) or :class:`FPoly`."""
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


def compose_terms(terms: dict, xs: Sequence[Any], R: Any, monomials: dict | None = None) -> Any:
    """``sum_a c_a prod_i xs[i]^a_i`` in the truncated ring ``R``.

    Every monomial ``prod_i xs[i]^a_i`` is formed once, from the monomial with one factor less
    (``monomials`` caches them; pass the same dict to calls with the same ``xs`` and ``R`` to
    share the products between calls).
    """
    cache: dict = {} if monomials is None else monomials

    def mono(mon: tuple) -> Any:
        hit = cache.get(mon)
        if hit is not None:
            return hit
        i = max(k for k, e in enumerate(mon) if e)
        lower = mon[:i] + (mon[i] - 1,) + mon[i + 1:]
        if not any(lower):
            val = xs[i]
        else:
            p = mono(lower)
            val = 0 if is_zero(p) else p * xs[i]
        cache[mon] = val
        return val

    acc: Any = 0
    for mon, c in terms.items():
        mon = tuple(mon)
        c = R.constant(c) if R.exact else float(c)
        if not any(mon):
            t: Any = c
        else:
            m = mono(mon)
            if is_zero(m):
                continue
            t = m * c
        if not is_zero(t):
            acc = acc + t
    return acc
