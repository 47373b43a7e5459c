"""Floating polynomials :class:`FPoly` (one dense coefficient vector per degree) and their ring.

Used by the engine for models given in floats (:class:`FloatPolyRing`: polynomials in the loop's
own variables, embedded into all joint variables on output) and by the local systems.
Coefficient vectors follow :func:`monomials`.
"""
from __future__ import annotations

from functools import lru_cache
from itertools import combinations_with_replacement
from math import comb
from typing import Any, Sequence

import numpy as np

__all__ = ["FloatPolyRing", "FPoly", "monomials"]


@lru_cache(maxsize=None)
def monomials(m: int, d: int) -> np.ndarray:
    """Exponent vectors of the monomials of degree ``d`` in ``m`` variables, shape ``(C(m+d-1, d), m)``.

    Ordered by :func:`itertools.combinations_with_replacement` of the
    variable indices (graded reverse lexicographic on the sorted index tuple).
    """
    n_mon = comb(m + d - 1, d) if m else (1 if d == 0 else 0)
    out = np.zeros((n_mon, m), dtype=np.int16)
    for k, idx in enumerate(combinations_with_replacement(range(m), d)):
        for i in idx:
            out[k, i] += 1
    return out


@lru_cache(maxsize=None)
def _binomial_table(top: int, d: int) -> np.ndarray:
    """``T[v, j] = C(v, j + 1)`` for ``v < top``, ``j < d`` (int64)."""
    t = np.zeros((max(top, 1), max(d, 1)), dtype=np.int64)
    for v in range(top):
        for j in range(d):
            t[v, j] = comb(v, j + 1)
    return t


def _colex_rank(idx: np.ndarray, m: int) -> np.ndarray:
    """Colexicographic rank of multisets given as row-sorted index arrays ``(N, d)``.

    A multiset ``i_1 <= ... <= i_d`` of ``{0..m-1}`` is the set ``c_j = i_j + j``;
    its colex rank is ``sum_j C(c_j, j + 1)`` (combinatorial number system), exact
    in int64 for every size used here, whatever ``m``.
    """
    d = idx.shape[1]
    if d == 0:
        return np.zeros(len(idx), dtype=np.int64)
    c = idx.astype(np.int64) + np.arange(d, dtype=np.int64)
    T = _binomial_table(m + d, d)
    return T[c, np.arange(d)].sum(axis=1)


@lru_cache(maxsize=None)
def _sorted_indices(m: int, d: int) -> np.ndarray:
    """The monomials of :func:`monomials` as sorted variable-index rows, shape ``(N, d)``."""
    if d == 0:
        return np.zeros((1, 0), dtype=np.int64)
    return np.array(list(combinations_with_replacement(range(m), d)), dtype=np.int64).reshape(-1, d)


@lru_cache(maxsize=None)
def _colex_position(m: int, d: int) -> np.ndarray:
    """``pos[r]`` = index in :func:`monomials` order of the monomial of colex rank ``r``."""
    ranks = _colex_rank(_sorted_indices(m, d), m)
    pos = np.empty(len(ranks), dtype=np.int64)
    pos[ranks] = np.arange(len(ranks), dtype=np.int64)
    return pos


def _fits_int64(m: int, d: int) -> bool:
    """Base-(d+1) codes of exponent vectors in m variables fit in int64."""
    return m * np.log2(d + 1) < 62


@lru_cache(maxsize=None)
def _index_lookup(m: int, d: int):
    """A function mapping exponent arrays ``(N, m)`` of degree ``d`` to monomial indices."""
    if m == 0:
        return lambda e: np.zeros(len(e), dtype=np.int64)
    if _fits_int64(m, d):
        mons = monomials(m, d)
        weights = (d + 1) ** np.arange(m, dtype=np.int64)
        codes = mons.astype(np.int64) @ weights
        order = np.argsort(codes)
        sorted_codes = codes[order]

        def lookup(e: np.ndarray) -> np.ndarray:
            return order[np.searchsorted(sorted_codes, e.astype(np.int64) @ weights)]
        return lookup
    pos = _colex_position(m, d)

    def lookup_colex(e: np.ndarray) -> np.ndarray:
        # exponent rows -> sorted index rows (np.repeat keeps the variable order), then colex rank
        e = np.asarray(e, dtype=np.int64)
        idx = np.repeat(np.tile(np.arange(m), len(e)), e.ravel()).reshape(len(e), d)
        return pos[_colex_rank(idx, m)]
    return lookup_colex


@lru_cache(maxsize=None)
def _product_index(m: int, a: int, b: int) -> np.ndarray:
    """Index of ``mon_a[i] * mon_b[j]`` among the degree ``a+b`` monomials, shape ``(N_a * N_b,)``.

    Without forming the ``(N_a N_b, m)`` exponent array: base-``(a+b+1)`` codes are additive
    (``code(e + f) = code(e) + code(f)``) when they fit in int64; otherwise the two sorted
    index rows are merged and ranked in colex order.
    """
    d = a + b
    if _fits_int64(m, d):
        weights = (d + 1) ** np.arange(m, dtype=np.int64)
        ca = monomials(m, a).astype(np.int64) @ weights
        cb = monomials(m, b).astype(np.int64) @ weights
        mons = monomials(m, d)
        codes = mons.astype(np.int64) @ weights
        order = np.argsort(codes)
        return order[np.searchsorted(codes[order], (ca[:, None] + cb[None, :]).ravel())]
    ia, ib = _sorted_indices(m, a), _sorted_indices(m, b)
    na, nb = len(ia), len(ib)
    merged = np.concatenate([np.repeat(ia, nb, axis=0), np.tile(ib, (na, 1))], axis=1)
    merged.sort(axis=1)
    return _colex_position(m, d)[_colex_rank(merged, m)]


class FPoly:
    """Floating polynomial in ``m`` variables: ``{degree: coefficient vector}``.

    Coefficient vectors follow :func:`monomials`.  Supports ``+ - *`` with
    other FPolys and with numbers; ``truncate`` drops degrees above a bound.
    """

    __slots__ = ("m", "c")

    def __init__(self, m: int, coeffs: dict[int, np.ndarray] | None = None):
        self.m = m
        self.c = coeffs if coeffs is not None else {}

    # construction
    @classmethod
    def constant(cls, m: int, value: float) -> "FPoly":
        return cls(m, {0: np.array([float(value)])}) if value != 0 else cls(m)

    @classmethod
    def variable(cls, m: int, i: int) -> "FPoly":
        v = np.zeros(m)
        v[i] = 1.0  # monomials(m, 1) is the identity ordering
        return cls(m, {1: v})

    # arithmetic
    def _coerce(self, other: Any) -> "FPoly":
        if isinstance(other, FPoly):
            return other
        return FPoly.constant(self.m, float(other))

    def __add__(self, other: Any) -> "FPoly":
        o = self._coerce(other)
        out = dict(self.c)
        for d, v in o.c.items():
            out[d] = out[d] + v if d in out else v
        return FPoly(self.m, out)

    __radd__ = __add__

    def __neg__(self) -> "FPoly":
        return FPoly(self.m, {d: -v for d, v in self.c.items()})

    def __sub__(self, other: Any) -> "FPoly":
        return self + (-self._coerce(other))

    def __rsub__(self, other: Any) -> "FPoly":
        return self._coerce(other) - self

    def __mul__(self, other: Any) -> "FPoly":
        if not isinstance(other, FPoly):
            f = float(other)
            if f == 0:
                return FPoly(self.m)
            return FPoly(self.m, {d: v * f for d, v in self.c.items()})
        out: dict[int, np.ndarray] = {}
        for da, va in self.c.items():
            for db, vb in other.c.items():
                d = da + db
                if da == 0:
                    prod = va[0] * vb
                elif db == 0:
                    prod = vb[0] * va
                else:
                    idx = _product_index(self.m, da, db)
                    prod = np.bincount(idx, weights=np.multiply.outer(va, vb).ravel(),
                                       minlength=comb(self.m + d - 1, d))
                out[d] = out[d] + prod if d in out else prod
        return FPoly(self.m, out)

    __rmul__ = __mul__

    # inspection
    def truncate(self, degree: int) -> "FPoly":
        return FPoly(self.m, {d: v for d, v in self.c.items() if d <= degree})

    def homogeneous(self, d: int) -> np.ndarray:
        v = self.c.get(d)
        return v if v is not None else np.zeros(comb(self.m + d - 1, d) if self.m else int(d == 0))

    def max_abs(self) -> float:
        return max((float(np.max(np.abs(v))) for v in self.c.values() if v.size), default=0.0)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Evaluate at points ``x`` of shape ``(..., m)``."""
        x = np.asarray(x, dtype=float)
        out = np.zeros(x.shape[:-1])
        for d, v in self.c.items():
            e = monomials(self.m, d)
            out = out + (np.prod(x[..., None, :] ** e, axis=-1) @ v)
        return out

    def terms(self, tol: float = 0.0) -> list[tuple[tuple[int, ...], float]]:
        out = []
        for d in sorted(self.c):
            e = monomials(self.m, d)
            for k in np.nonzero(np.abs(self.c[d]) > tol)[0]:
                out.append((tuple(int(a) for a in e[k]), float(self.c[d][k])))
        return out

    def embed(self, joints: Sequence[int], n: int) -> "FPoly":
        """Re-express in ``n`` variables, local variable ``i`` becoming variable ``joints[i]``."""
        out = {}
        joints = np.asarray(joints, dtype=np.int64)
        for d, v in self.c.items():
            e_loc = monomials(self.m, d)
            e = np.zeros((len(e_loc), n), dtype=np.int64)
            # a variable may occur at several loop positions (mimic joints): add, do not overwrite
            np.add.at(e.T, joints, e_loc.T)
            idx = _index_lookup(n, d)(e) if n else np.zeros(len(e), dtype=np.int64)
            w = np.zeros(comb(n + d - 1, d) if n else 1)
            np.add.at(w, idx, v)
            out[d] = w
        return FPoly(n, out)


class FloatPolyRing:
    """Floating polynomials, computed per loop in the loop's own variables."""

    exact = False

    def __init__(self, n: int):
        self.n = n

    def constant(self, value: Any, joints: Sequence[int]) -> FPoly:
        return FPoly.constant(len(joints), float(value))

    def zero(self, joints: Sequence[int]) -> FPoly:
        return FPoly(len(joints))

    def variables(self, joints: Sequence[int]) -> list:
        return [FPoly.variable(len(joints), i) for i in range(len(joints))]

    def scale(self, c: Any, factor: Any) -> Any:
        return c * float(factor)

    def terms(self, c: Any, joints: Sequence[int], tol: float = 0.0) -> list[tuple[tuple[int, ...], float]]:
        if not isinstance(c, FPoly):
            return [] if float(c) == 0 else [((0,) * self.n, float(c))]
        if len(set(joints)) < len(joints):      # a variable at several loop positions (mimic): merge its monomials
            return c.embed(joints, self.n).terms(tol)
        out = []
        for e, v in c.terms(tol):
            full = [0] * self.n
            for i, k in enumerate(e):
                full[joints[i]] += k
            out.append((tuple(full), v))
        return out
