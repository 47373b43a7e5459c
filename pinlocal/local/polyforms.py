"""Polynomials as ``{exponents: coefficient}`` dicts, and the factoring of homogeneous forms.

The germ algorithms of ``d >= 3`` (:mod:`.splitting`, :mod:`.germ_quadratic`) work on truncated power
series stored as dicts (exponent tuples of length ``d`` -> ``fmpq`` or float).  This module has the
arithmetic they share and :func:`factor_form`, which splits a lowest-order form ``G`` into pairwise
coprime factors:

* exact forms: over ``Q`` (sympy ``factor_list``); a power ``f^k`` of an irreducible factor is one
  factor (the pieces of ``V`` tangent to ``{f = 0}`` are decided later, from the lifted factor);
* floating forms (or exact forms whose real factors are irrational): **numerical factoring** into
  real linear factors and one cofactor.  A real linear factor ``L`` of ``G`` vanishes on a hyperplane
  that meets a random 2-plane ``{s a + b}`` in a line: the real roots of ``s -> G(s a + b)`` (Newton-
  polished on ``G`` itself) are candidates, and at a simple root ``x`` the gradient ``grad G(x)`` is
  parallel to ``L`` (``G = L R`` gives ``grad G = R(x) grad L`` on ``{L = 0}``).  A candidate is kept
  when the division ``G = L R`` is exact up to ``Tolerances.membership`` (least squares, relative to
  the size of ``G``).  The product of the factors is compared with ``G``: that residual is reported
  (:attr:`FormFactors.residual`), and the pieces built from the factors are confirmed on the true ``V``
  by the caller.  Repeated linear factors (``L^2 | G``: the gradient vanishes on ``{L = 0}``) stay in
  the cofactor.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import flint
import numpy as np

from ..rings import to_fmpq
from ..rings.floating import monomials as _monomial_array
from ..tolerances import Tolerances

__all__ = ["FormFactors", "factor_form", "numeric_linear_factors"]


def homogeneous(e: dict, k: int) -> dict:
    """The homogeneous part of degree ``k``."""
    return {m: c for m, c in e.items() if sum(m) == k}


def lowest(e: dict) -> int:
    """Lowest total degree of a non-empty dict."""
    return min(sum(m) for m in e)


def mul(a: dict, b: dict) -> dict:
    out: dict = {}
    for ma, ca in a.items():
        for mb, cb in b.items():
            m = tuple(x + y for x, y in zip(ma, mb))
            out[m] = out.get(m, 0) + ca * cb
    return {m: c for m, c in out.items() if c != 0}


def monomials(d: int, k: int) -> list[tuple]:
    """Exponent tuples of the monomials of degree ``k`` in ``d`` variables (the order of
    :func:`pinlocal.rings.floating.monomials`, as tuples for dict keys)."""
    return [tuple(int(x) for x in row) for row in _monomial_array(d, k)]


def symmetric(G: dict, d: int) -> np.ndarray:
    """The symmetric matrix ``S`` of a quadratic form, ``G(u) = u^T S u`` (floats), shape ``(d, d)``."""
    S = np.zeros((d, d))
    for m, c in G.items():
        idx = [i for i in range(d) for _ in range(m[i])]
        if idx[0] == idx[1]:
            S[idx[0], idx[0]] += float(c)
        else:
            S[idx[0], idx[1]] += float(c) / 2
            S[idx[1], idx[0]] += float(c) / 2
    return S


def derivative(e: dict, i: int) -> dict:
    """``d e / d u_i``."""
    out = {}
    for m, c in e.items():
        if m[i]:
            mm = list(m)
            mm[i] -= 1
            out[tuple(mm)] = c * m[i]
    return out


def evaluator(polys: Sequence[dict], d: int) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Values and Jacobian (shapes ``(m,)``, ``(m, d)``) of polynomials at ``u`` (floats)."""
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


# ------------------------------------------------------------------ factoring

@dataclass(frozen=True)
class FormFactors:
    """Pairwise coprime factors of a homogeneous form ``G = prod_i factors[i]``.

    Attributes
    ----------
    factors : list of dict
        Homogeneous factors (the constant is folded into the first); ``fmpq`` when exact.
    exact : bool
        The factors are exact rationals (over ``Q``); otherwise floats from numerical factoring.
    residual : float
        ``max |coefficients of G - prod factors| / max |coefficients of G|`` (0 when exact).
    linear : list of bool
        Per factor: it is a (simple) linear form.
    """

    factors: list
    exact: bool
    residual: float
    linear: list


def _rational_factors(G: dict, d: int) -> list[dict] | None:
    """Factor an exact form over ``Q`` (sympy): one factor per irreducible power; ``None``: irreducible."""
    import sympy as sp
    xs = sp.symbols(f"u1:{d + 1}")
    expr = sum(sp.Rational(int(c.p), int(c.q)) * sp.Mul(*[x ** k for x, k in zip(xs, m)]) for m, c in G.items())
    const, facs = sp.factor_list(sp.expand(expr), *xs)
    if len(facs) < 2:
        return None
    out = []
    for f, mult in facs:
        P = sp.Poly(sp.expand(f ** mult), *xs)
        out.append({tuple(int(k) for k in mon): to_fmpq(c) for mon, c in zip(P.monoms(), P.coeffs())})
    c0 = to_fmpq(const)
    out[0] = {m: c * c0 for m, c in out[0].items()}
    return out


def _divide_linear(G: dict, L: np.ndarray, d: int, p: int) -> tuple[dict, float]:
    """Least-squares ``G = L R`` (``R`` of degree ``p - 1``): the cofactor and the relative residual."""
    rows = monomials(d, p)
    rix = {m: i for i, m in enumerate(rows)}
    cols = monomials(d, p - 1)
    A = np.zeros((len(rows), len(cols)))
    for j, mu in enumerate(cols):
        for i in range(d):
            if L[i] != 0.0:
                m = list(mu)
                m[i] += 1
                A[rix[tuple(m)], j] += L[i]
    b = np.array([float(G.get(m, 0.0)) for m in rows])
    x, *_ = np.linalg.lstsq(A, b, rcond=None)
    scale = max(float(np.max(np.abs(b))), 1e-300)
    return {mu: float(v) for mu, v in zip(cols, x) if v != 0.0}, float(np.max(np.abs(A @ x - b))) / scale


def _form_eval(G: dict, d: int) -> Callable[[np.ndarray], tuple[float, np.ndarray]]:
    ev = evaluator([G], d)
    return lambda x: (float(ev(x)[0][0]), ev(x)[1][0])


def _real_roots_on_plane(G: dict, d: int, p: int, a: np.ndarray, b: np.ndarray, tols: Tolerances) -> list:
    """Points ``x = s a + b`` with ``G(x) = 0`` (real roots of the restriction, Newton-polished on ``G``)."""
    f = _form_eval(G, d)
    ss = np.cos(np.pi * (np.arange(p + 1) + 0.5) / (p + 1)) * 2.0      # Chebyshev nodes on [-2, 2]
    vals = np.array([f(s * a + b)[0] for s in ss])
    coef = np.polyfit(ss, vals, p)
    out = []
    for r in np.roots(coef) if np.any(coef) else []:
        if abs(r.imag) > np.sqrt(tols.real_part) * max(1.0, abs(r)):
            continue
        s = float(r.real)
        for _ in range(30):
            v, g = f(s * a + b)
            dv = float(g @ a)
            if dv == 0.0:
                break
            step = v / dv
            s -= step
            if abs(step) <= 1e-15 * max(1.0, abs(s)):
                break
        out.append(s * a + b)
    return out


def numeric_linear_factors(G: dict, d: int, tols: Tolerances, seed: int = 0, planes: int = 3
                           ) -> tuple[list[np.ndarray], dict, float]:
    """Real simple linear factors of a floating form (module docstring).

    Returns
    -------
    (linear factors as coefficient vectors (d,), cofactor dict, relative residual of G - prod L * cofactor)
    """
    rng = np.random.default_rng(seed)
    rest = {m: float(c) for m, c in G.items()}
    p = lowest(rest)
    found: list[np.ndarray] = []
    for _ in range(planes):
        progress = True
        while progress and p >= 1:
            progress = False
            a, b = rng.normal(size=d), rng.normal(size=d)
            for x in _real_roots_on_plane(rest, d, p, a, b, tols):
                _, g = _form_eval(rest, d)(x)
                gn = float(np.linalg.norm(g))
                big = max(abs(v) for v in rest.values()) * max(float(np.linalg.norm(x)), 1.0) ** (p - 1)
                if not gn > np.sqrt(tols.membership) * big:
                    continue                       # a multiple root: L^2 | G, left in the cofactor
                L = g / gn
                R, res = _divide_linear(rest, L, d, p)
                if res <= tols.membership:
                    found.append(L)
                    rest, p = (R if R else {(0,) * d: 0.0}), p - 1
                    progress = True
                    break
    prod: dict = {m: c for m, c in rest.items()}
    for L in found:
        prod = mul(prod, {tuple(1 if k == i else 0 for k in range(d)): float(L[i]) for i in range(d) if L[i] != 0})
    keys = set(prod) | set(G)
    scale = max(max(abs(float(v)) for v in G.values()), 1e-300)
    residual = max(abs(float(prod.get(k, 0.0)) - float(G.get(k, 0.0))) for k in keys) / scale
    return found, rest, residual


def factor_form(G: dict, d: int, exact: bool, tols: Tolerances) -> FormFactors | None:
    """Pairwise coprime factors of the form ``G`` (module docstring); ``None`` when it does not split.

    Exact forms are factored over ``Q`` first; when ``Q`` gives no splitting, they are factored
    numerically like floating forms (irrational real factors, e.g. ``u1^2 - 2 u2^2``).
    """
    if exact:
        facs = _rational_factors(G, d)
        if facs is not None:
            lin = [lowest(f) == 1 for f in facs]
            return FormFactors(facs, True, 0.0, lin)
    found, rest, residual = numeric_linear_factors(G, d, tols)
    if residual > tols.membership:
        return None
    has_rest = lowest(rest) >= 1 and any(v != 0.0 for v in rest.values())
    if len(found) + int(has_rest) < 2:
        return None
    facs = [{tuple(1 if k == i else 0 for k in range(d)): float(L[i]) for i in range(d) if L[i] != 0} for L in found]
    lin = [True] * len(found)
    if has_rest:
        facs.append(rest)
        lin.append(False)
    else:                                   # a constant cofactor: fold it into the first linear factor
        c = float(rest.get((0,) * d, 1.0))
        facs[0] = {m: v * c for m, v in facs[0].items()}
    return FormFactors(facs, False, residual, lin)


def zero_of(exact: bool):
    return flint.fmpq(0) if exact else 0.0
