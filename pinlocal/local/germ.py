"""Real local dimension, half-branches and type of ``{g = 0}`` at ``0 in R^d`` (:mod:`pinlocal.local` step 3).

:func:`germ` dispatches: ``d = 0`` and vanishing equations directly, equations with a linear part
eliminated first (implicit function theorem on truncated series, :func:`_eliminate`), ``d = 1``
from the lowest order, ``d = 2`` by :mod:`.puiseux`, ``d >= 3`` by :mod:`.germ_numeric`.
"""
from __future__ import annotations

from typing import Any, Sequence

import flint
import numpy as np

from ..errors import UnsupportedError
from ..linalg import numerical_rank, pivots as _pivots, rref_pivots as _rref_pivots
from ..rings import (FSeriesRing, QSeriesRing, compose_terms, export, float_coeff_matrix, is_zero,
                     linear_combination, poly_dict, to_fmpq)
from ..tolerances import Tolerances
from .exact_real import MAX_BEZOUT, bezout, exact_isolated, real_projective_zeros
from .germ_numeric import _germ_high, curves_through
from .germ_types import ConeLine, Germ, HalfBranch, _series_mul
from .puiseux import _germ2
from .splitting import SplitGerm, obstruction_note, split_germ

__all__ = ["germ"]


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
        return Germ.isolated(0, order)
    if not eqs:
        hb = []
        if d == 1:
            hb = [HalfBranch(np.array([1.0]), True, 1, np.array([[0.0, 1.0]])),
                  HalfBranch(np.array([-1.0]), True, 1, np.array([[0.0, -1.0]]))]
        return Germ.regular(d, order, half_branches=hb)
    mins = [min(sum(m) for m in e) for e in eqs]
    m_min = min(mins)
    if m_min == 0:
        return Germ.isolated(d, order, min_order=0)    # 0 is not even a solution
    if m_min == 1:
        return _eliminate(eqs, d, order, exact, tols)
    if d == 1:
        return Germ.isolated(1, order, min_order=m_min, cone_lines=[ConeLine(np.array([1.0]), (1,), m_min)],
                             cone_order=m_min)
    if d == 2:
        return _germ2(eqs, order, exact, tols, m_min)
    split = split_germ(eqs, d, order, exact, tols, lambda sub, k, o, ex: _germ(sub, k, o, ex, tols))
    if split is not None:
        return split
    if exact:       # exact models decide exactly (Groebner bases over Q) before any numerical search
        iso = exact_isolated(eqs, d, order, m_min)
        if iso is not None:
            return iso
        lows = [{m: c for m, c in e.items() if sum(m) == min(sum(k) for k in e)} for e in eqs]
        if bezout(lows, d) <= MAX_BEZOUT:
            zeros = real_projective_zeros(lows, d)
            if zeros is not None:      # every real tangent direction, exactly: the curves through them
                return curves_through(eqs, zeros, d, order, m_min, tols)
    try:
        return _germ_high(eqs, d, order, m_min, tols)
    except UnsupportedError as exc:
        why = obstruction_note(eqs, d, order, exact, tols)
        if why is None:
            raise
        raise UnsupportedError(f"real germ in {d} kernel coordinates: {why}; not decided") from exc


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
        return Germ.isolated(d, order, min_order=1, sequence=[(1, 0)])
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
        vals = [compose_terms(eqs[a], us, R) for a in rows]
        corr = [linear_combination(Mi[i], vals) for i in range(rho)]
        if all(is_zero(c) for c in corr):
            break
        for i, p in enumerate(piv):
            us[p] = us[p] - corr[i] if not is_zero(corr[i]) else us[p]
    rest = [compose_terms(eqs[a], us, R) for a in range(len(eqs)) if a not in rows]
    sub = _as_dicts([export(v, R) for v in rest if not is_zero(v)], d2, order, exact)
    if not exact:
        # cancellation leaves round-off: measure it against the input equations, not against itself
        ref = max(abs(float(c)) for e in eqs for c in e.values())
        sub = [f for f in ({m: c for m, c in e.items() if abs(c) > tols.zero * ref} for e in sub) if f]
        sub = _clean(sub, tols.zero)
    inner = _germ(sub, d2, order, exact, tols)
    # map back through v -> u(v)
    C, E = float_coeff_matrix(us, R, d)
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
    if isinstance(inner, SplitGerm):
        return _split_through(inner, C, E, hbs, lines, order, d)
    return Germ(local_dimension=inner.local_dimension, half_branches=hbs, type=inner.type, order=order,
                min_order=inner.min_order, cone_lines=lines, cone_order=inner.cone_order,
                cone_dimension=inner.cone_dimension, d=d)


def _split_through(inner: SplitGerm, C: np.ndarray, E: np.ndarray, hbs: list, lines: list, order: int,
                   d: int) -> SplitGerm:
    """A split germ in the eliminated coordinates ``v`` carried back through ``u = u(v)``."""
    def sampler(s: float, rng) -> list:
        out = []
        for v in inner.sampler(s, rng) if inner.sampler is not None else []:
            mon = np.prod(v[None, :] ** E, axis=1)
            out.append(C @ mon)
        return out
    return SplitGerm(local_dimension=inner.local_dimension, half_branches=hbs, type=inner.type, order=order,
                     min_order=inner.min_order, cone_lines=lines, cone_order=inner.cone_order,
                     cone_dimension=inner.cone_dimension, d=d, sequence=inner.sequence,
                     components=inner.components, method=inner.method, sampler=sampler, notes=inner.notes)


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
