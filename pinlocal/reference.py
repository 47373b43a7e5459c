"""Independent reference implementations of the loop differentials (for tests and benchmarks).

Nothing here is used by the product code: these are deliberately simple,
obviously correct and slow second implementations against which the
engine (:mod:`pinlocal.expansion`, the seed's recursion dSk, hk, dkf,
dkfinv) is checked.

* :func:`nested_bracket_screws` -- the explicit nested-bracket formula
  (seed eqs. dnS, dnS2): with the signed screws ``Z_j`` of a loop at ``q0``,

      d^k S_i(x) = sum_{|a|=k} k!/a! x^a ad_{Z_1}^{a_1} ... ad_{Z_{i-1}}^{a_{i-1}} Z_i,

  ``ad_{Z_1}`` outermost (it is ``Ad_{exp(x_1 Z_1) ... exp(x_{i-1} Z_{i-1})} Z_i``
  expanded factor by factor).
* :func:`product_series` -- the differentials of ``f = prod_j exp(x_j hat Z_j)``
  read off the product of the exponential series,

      d^k f(x) = sum_{|a|=k} k!/a! x^a hatZ_1^{a_1} ... hatZ_m^{a_m}.

* :func:`brute_force_series` -- sympy: the closed-form exponentials
  ``exp(t x_j hat Z_j)`` (Rodrigues / Chasles) multiplied as truncated
  Taylor series in ``t``; ``d^k f(x) = k! [t^k]``.  Small cases only.

Polynomials are returned as dicts ``{exponents: coefficient}`` with one
exponent per loop position (the loop's own variables ``x_1..x_m``); zero
coefficients are dropped.  Coefficients are ``flint.fmpq`` for exact input
(``exact=True``), floats otherwise, sympy expressions for the brute force.
"""
from __future__ import annotations

from fractions import Fraction
from math import factorial
from typing import Any, Iterator, Sequence

import flint
import numpy as np
import sympy as sp

__all__ = ["multi_indices", "nested_bracket_screws", "product_series", "brute_force_series",
           "closed_form_exp_sympy", "engine_poly_dict", "to_coefficient"]

PolyDict = dict  # {tuple[int, ...]: coefficient}


def to_coefficient(value: Any, exact: bool) -> Any:
    """A screw entry as ``flint.fmpq`` (exact) or ``float``."""
    if not exact:
        return float(value)
    if isinstance(value, flint.fmpq):
        return value
    if isinstance(value, (int, Fraction)):
        f = Fraction(value)
    else:
        r = sp.Rational(sp.nsimplify(value) if isinstance(value, str) else value)
        f = Fraction(int(r.p), int(r.q))
    return flint.fmpq(f.numerator, f.denominator)


def multi_indices(m: int, k: int) -> Iterator[tuple[int, ...]]:
    """All ``a`` in N^m with ``|a| = k`` (lexicographically decreasing)."""
    if m == 0:
        if k == 0:
            yield ()
        return
    for a0 in range(k, -1, -1):
        for rest in multi_indices(m - 1, k - a0):
            yield (a0,) + rest


def _ad(z: np.ndarray) -> np.ndarray:
    """6x6 matrix of ``ad_Z`` (omega first), entries of z's dtype."""
    w, v = z[:3], z[3:]

    def sk(u):
        o = u[0] * 0
        return np.array([[o, -u[2], u[1]], [u[2], o, -u[0]], [-u[1], u[0], o]], dtype=z.dtype)
    out = np.empty((6, 6), dtype=z.dtype)
    out[:3, :3] = sk(w)
    out[3:, 3:] = sk(w)
    out[3:, :3] = sk(v)
    out[:3, 3:] = w[0] * 0
    return out


def _hat(z: np.ndarray) -> np.ndarray:
    o = z[0] * 0
    w1, w2, w3, v1, v2, v3 = z
    return np.array([[o, -w3, w2, v1], [w3, o, -w1, v2], [-w2, w1, o, v3], [o, o, o, o]], dtype=z.dtype)


def _as_array(screws: Sequence[Sequence[Any]], exact: bool) -> list[np.ndarray]:
    dt = object if exact else float
    return [np.array([to_coefficient(e, exact) for e in z], dtype=dt) for z in screws]


def _add(d: PolyDict, key: tuple, value: np.ndarray) -> None:
    if key in d:
        d[key] = d[key] + value
    else:
        d[key] = value


def nested_bracket_screws(screws: Sequence[Sequence[Any]], order: int, exact: bool = True
                          ) -> list[list[list[PolyDict]]]:
    """``d^k S_i`` of a loop by the nested-bracket formula (seed eqs. dnS, dnS2).

    Parameters
    ----------
    screws : m screws (6 numbers each)
        Signed screws ``Z_j`` of the loop at ``q0``, in loop order.
    order : int
        Highest ``k``.
    exact : bool
        ``flint.fmpq`` arithmetic (entries must be rational) or floats.

    Returns
    -------
    list
        ``out[k][i][c]`` = component ``c`` (0..5) of ``d^k S_i`` as a dict
        ``{a: coefficient}`` over the loop's variables, ``k = 0..order``.

    Examples
    --------
    Two parallel revolute axes one apart: ``d S_2 = x_1 [Z_1, Z_2]``.

    >>> d = nested_bracket_screws([[0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -1, 0]], 1)
    >>> {c: dict(p) for c, p in enumerate(d[1][1]) if p}
    {3: {(1, 0): 1}}
    """
    Z = _as_array(screws, exact)
    m = len(Z)
    ads = [_ad(z) for z in Z]
    out = []
    for k in range(order + 1):
        level = []
        for i in range(m):
            acc: PolyDict = {}

            def rec(j: int, remaining: int, vec: np.ndarray, expo: list[int], coeff: int) -> None:
                # apply ad_{Z_j}^{a_j} innermost-first: j runs from i-1 down to 0
                if j < 0:
                    if remaining == 0:
                        _add(acc, tuple(expo), vec * coeff)
                    return
                v = vec
                for a in range(remaining + 1):
                    expo[j] = a
                    rec(j - 1, remaining - a, v, expo, coeff // factorial(a))
                    v = ads[j].dot(v)
                expo[j] = 0

            rec(i - 1, k, Z[i], [0] * m, factorial(k))
            level.append(_split(acc, 6))
        out.append(level)
    return out


def product_series(screws: Sequence[Sequence[Any]], order: int, exact: bool = True) -> list[list[list[PolyDict]]]:
    """``d^k f`` of ``f = prod_j exp(x_j hat Z_j)`` from the product of exponential series.

    ``d^k f(x) = sum_{|a|=k} k!/a! x^a hatZ_1^{a_1} ... hatZ_m^{a_m}`` (seed eq. dkf1
    with ``d^a f = prod hatZ_j^{a_j}`` at ``q0``).

    Returns
    -------
    list
        ``out[k][r][c]`` = entry ``(r, c)`` of the 4x4 matrix ``d^k f`` as a
        dict over the loop's variables, ``k = 1..order`` (``out[0]`` is ``None``).

    Examples
    --------
    >>> d = product_series([[0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -1, 0]], 2)
    >>> sorted(d[2][0][0].items())     # -(x1 + x2)^2 from the rotation about z
    [((0, 2), -1), ((1, 1), -2), ((2, 0), -1)]
    """
    Z = _as_array(screws, exact)
    m = len(Z)
    hats = [_hat(z) for z in Z]
    one = to_coefficient(1, exact)
    eye = np.array([[one if r == c else one * 0 for c in range(4)] for r in range(4)], dtype=Z[0].dtype if m else float)
    out: list = [None]
    for k in range(1, order + 1):
        acc: PolyDict = {}

        def rec(j: int, remaining: int, mat: np.ndarray, expo: list[int], coeff: int) -> None:
            if j == m:
                if remaining == 0:
                    _add(acc, tuple(expo), mat * coeff)
                return
            M = mat
            for a in range(remaining + 1):
                expo[j] = a
                rec(j + 1, remaining - a, M, expo, coeff // factorial(a))
                M = M.dot(hats[j])
            expo[j] = 0

        rec(0, k, eye, [0] * m, factorial(k))
        flat = {e: v.reshape(-1) for e, v in acc.items()}
        entries = _split(flat, 16)
        out.append([entries[4 * r:4 * r + 4] for r in range(4)])
    return out


def _split(acc: PolyDict, size: int) -> list[PolyDict]:
    """``{a: vector}`` -> one ``{a: scalar}`` per component, zeros dropped."""
    comps: list[PolyDict] = [{} for _ in range(size)]
    for e, vec in acc.items():
        for c in range(size):
            if vec[c] != 0:
                comps[c][e] = vec[c]
    return comps


# --------------------------------------------------------------------------
# brute force with sympy
# --------------------------------------------------------------------------

def closed_form_exp_sympy(screw: Sequence[Any], theta: sp.Expr, sin: Any = sp.sin,
                          cos: Any = sp.cos) -> sp.Matrix:
    """Closed-form ``exp(theta hat Z)`` as a sympy 4x4 matrix.

    Revolute/helical (``|w| = 1``): ``R = I + sin(theta) W + (1 - cos(theta)) W^2``,
    ``p = (I - R)(w x v) + w w^T v theta``.  Prismatic (``w = 0``): ``R = I``, ``p = v theta``.
    ``sin`` and ``cos`` may be replaced (e.g. by their Taylor polynomials).

    Examples
    --------
    >>> th = sp.Symbol("th")
    >>> closed_form_exp_sympy([0, 0, 1, 0, -1, 0], th)[:2, 3].T   # rotation about the axis through (1, 0, 0)
    Matrix([[1 - cos(th), -sin(th)]])
    """
    z = [sp.sympify(e) for e in screw]
    w = sp.Matrix(z[:3])
    v = sp.Matrix(z[3:])
    out = sp.eye(4)
    if all(sp.simplify(e) == 0 for e in w):
        out[:3, 3] = v * theta
        return out
    if sp.simplify(w.dot(w) - 1) != 0:
        raise ValueError("closed_form_exp_sympy: the angular part must be a unit vector")
    W = sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    R = sp.eye(3) + sin(theta) * W + (1 - cos(theta)) * W * W
    out[:3, :3] = R
    out[:3, 3] = (sp.eye(3) - R) * w.cross(v) + w * (w.dot(v)) * theta
    return out


def brute_force_series(screws: Sequence[Sequence[Any]], order: int,
                       x: Sequence[Any] | None = None) -> list[sp.Matrix]:
    """``d^k f(x)`` for ``k = 0..order`` from sympy series of the closed-form exponentials.

    ``t -> prod_j exp(t x_j hat Z_j)`` is expanded in ``t``; each factor's
    closed form is Taylor-expanded with :func:`sympy.series`, the product is
    truncated at ``t^order``, and ``d^k f(x) = k! [t^k]`` (a homogeneous
    polynomial of degree ``k`` in ``x_1..x_m``).

    ``x`` (optional): a numeric direction (rationals keep it exact); then
    the series is univariate in ``t`` and ``out[k]`` holds the numbers
    ``d^k f(x)`` -- much cheaper, for random-direction checks.

    Returns
    -------
    list of sympy.Matrix
        ``out[k]`` (4x4) in the symbols ``x1..xm``; ``out[0]`` is the identity.

    Examples
    --------
    >>> d = brute_force_series([[0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -1, 0]], 2)
    >>> sp.expand(d[2][0, 0])
    -x1**2 - 2*x1*x2 - x2**2
    """
    t, s = sp.symbols("t s")
    xs = sp.symbols(f"x1:{len(screws) + 1}") if x is None else [sp.nsimplify(v) for v in x]
    # Taylor polynomials of sin and cos to degree `order` (sympy.series), substituted into the
    # closed form: the t-series of exp(t x_j hat Z_j) up to t^order
    sin_s = sp.series(sp.sin(s), s, 0, order + 1).removeO()
    cos_s = sp.series(sp.cos(s), s, 0, order + 1).removeO()
    gens = (t,) if x is not None else (t,) + tuple(xs)
    prod = None
    for z, xj in zip(screws, xs):
        E = closed_form_exp_sympy(z, t * xj, sin=lambda a: sin_s.subs(s, a), cos=lambda a: cos_s.subs(s, a))
        # entries as polynomials in t (and x) with sympy's Poly arithmetic, truncated at t^order
        Ep = [[_truncate_poly(sp.Poly(sp.expand(E[r, c]), *gens), order) for c in range(4)] for r in range(4)]
        if prod is None:
            prod = Ep
            continue
        prod = [[_truncate_poly(sum((prod[r][i] * Ep[i][c] for i in range(4)), sp.Poly(0, *gens)), order)
                 for c in range(4)] for r in range(4)]
    if prod is None:
        prod = [[sp.Poly(int(r == c), *gens) for c in range(4)] for r in range(4)]
    out = []
    for k in range(order + 1):
        out.append(sp.Matrix(4, 4, lambda r, c: sp.expand(
            sum((cf * sp.prod([g**e for g, e in zip(gens[1:], mon[1:])])
                 for mon, cf in prod[r][c].terms() if mon[0] == k), sp.Integer(0)) * factorial(k))))
    return out


def _truncate_poly(p: sp.Poly, order: int) -> sp.Poly:
    """Drop the terms of degree > order in the first generator (t)."""
    terms = [(m, c) for m, c in p.terms() if m[0] <= order]
    return sp.Poly.from_dict(dict(terms), *p.gens, domain=p.domain) if terms else sp.Poly(0, *p.gens, domain=p.domain)


# --------------------------------------------------------------------------
# reading the engine's output in the same form
# --------------------------------------------------------------------------

def engine_poly_dict(expansion: Any, l: int, c: Any) -> PolyDict:
    """A ring element of ``expansion`` (loop ``l``) as ``{local exponents: coefficient}``.

    ExactRing polynomials are global (``x_1..x_n``); they are restricted to the
    loop's joints (a parameter-free expansion is assumed).  FloatPolyRing
    polynomials are already in the loop's own variables.
    """
    joints = expansion.mechanism.loops[l].joints
    ring = expansion.ring
    out: PolyDict = {}
    if ring.exact:
        for e, q in ring.terms(c):
            if any(e[len(expansion.mechanism.joints):]):
                raise ValueError("engine_poly_dict: parameters present")
            if any(e[j] for j in range(expansion.mechanism.n) if j not in joints):
                raise ValueError("engine_poly_dict: variable outside the loop")
            out[tuple(e[j] for j in joints)] = q
        return out
    if hasattr(c, "terms"):
        return {e: v for e, v in c.terms() if v != 0}
    return {} if float(c) == 0 else {(0,) * len(joints): float(c)}
