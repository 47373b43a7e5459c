"""Real germs in ``d >= 3`` kernel coordinates without linear terms (numerical, :mod:`pinlocal.local` step 3).

An isolated point is certified when the lowest-order forms have no common real zero on the unit
sphere (``Tolerances.isolated``); otherwise non-degenerate common zeros give smooth curves
(implicit function theorem after a weighted blow-up), checked against all equations.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import UnsupportedError
from ..linalg import numerical_rank, pivots as _pivots
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .germ_types import ConeLine, Germ, HalfBranch, _contact, _eval_along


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
    forms = []
    for e in eqs:
        mj = min(sum(mm) for mm in e)
        f = {mm: c for mm, c in e.items() if sum(mm) == mj}
        forms.append((mj, _form_evaluator(f, d), _form_gradient(f, d)))
    for i in sorted({mj for mj, _, _ in forms}):
        active = [(f, g) for mj, f, g in forms if mj <= i]
        if sphere_minimum(active, d, starts, tols=tols) > tols.isolated:
            seq = [(k, d) for k in range(1, m_min)] + [(k, None) for k in range(m_min, i)] + [(i, 0)]
            return Germ.isolated(d, order, min_order=m_min, cone_order=i, sequence=seq)
    return _germ_high_curves(eqs, forms, d, order, m_min, tols)


def sphere_minimum(forms: list, d: int, starts: int = 60, seed: int = 12345, *,
                   tols: Tolerances = DEFAULT_TOLERANCES) -> float:
    """Smallest ``sum_j G_j(a)^2`` found on the unit sphere (seeded multi-start least squares).

    ``forms``: ``(evaluator, gradient)`` pairs of homogeneous forms scaled to unit largest
    coefficient (:func:`_form_evaluator`, :func:`_form_gradient`).  A numerical search: the caller
    compares the result with ``Tolerances.isolated``, so the search stops as soon as the minimum is
    at most ``tols.isolated`` (the comparison cannot change any more).
    """
    from scipy.optimize import least_squares

    def res(x):
        return np.concatenate([[f(x) for f, _ in forms], [(x @ x - 1) / 2]])

    def jac(x):
        return np.vstack([np.array([g(x) for _, g in forms]), x[None, :]])

    best = np.inf
    for x0 in np.random.default_rng(seed).normal(size=(starts, d)):
        stop = tols.solver_stop
        sol = least_squares(res, x0 / np.linalg.norm(x0), jac=jac, xtol=stop, ftol=stop, gtol=stop)
        nrm = np.linalg.norm(sol.x)
        if not nrm > 1e-12:         # guards the division only (the solution has norm 1 otherwise)
            continue
        a = sol.x / nrm
        best = min(best, float(np.sum([f(a) ** 2 for f, _ in forms])))
        if best <= tols.isolated:
            break
    return best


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
    low = lowest_forms(eqs, d)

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
            if np.linalg.norm(step) < tols.newton_step:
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
        stop = tols.solver_stop
        sol = least_squares(res2, x0, jac=jac2, xtol=stop, ftol=stop, gtol=stop)
        if not np.linalg.norm(sol.x) > 1e-12 or float(np.sum(res(sol.x) ** 2)) > tols.isolated:
            continue                # (the norm test guards the division only)
        a0 = sol.x / np.linalg.norm(sol.x)
        if any(min(np.linalg.norm(a0 - z), np.linalg.norm(a0 + z)) < tols.same_start for z in zeros):
            continue
        a = polish(a0)
        if np.max(np.abs(res(a))) > tols.common_zero:
            raise UnsupportedError(f"real germ in {d} kernel coordinates: the lowest forms nearly vanish at a "
                                   "direction that is not a common zero; not decided")
        if not any(min(np.linalg.norm(a - z), np.linalg.norm(a + z)) < tols.same_direction for z in zeros):
            zeros.append(a)
    return curves_through(eqs, zeros, d, order, m_min, tols)


def lowest_forms(eqs: list[dict], d: int) -> list:
    """``(m_j, evaluator, gradient)`` of the lowest-order form of every equation (scaled to unit coefficient)."""
    low = []
    for e in eqs:
        mj = min(sum(mm) for mm in e)
        f = {mm: c for mm, c in e.items() if sum(mm) == mj}
        low.append((mj, _form_evaluator(f, d), _form_gradient(f, d)))
    return low


def curves_through(eqs: list[dict], zeros: list, d: int, order: int, m_min: int, tols: Tolerances) -> Germ:
    """The germ made of one smooth curve tangent to each non-degenerate common zero ``a`` of the lowest forms.

    ``zeros``: unit vectors (one per line ``+-a``), every real common zero of the lowest forms (the
    caller's claim: a numerical search in :func:`_germ_high_curves`, an exact elimination in
    :mod:`.exact_real`).  Blow-up ``u = t (a + T w)`` and the implicit function theorem (docstring of
    :func:`_germ_high_curves`); a degenerate zero raises UnsupportedError.
    """
    low = lowest_forms(eqs, d)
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
    return Germ(local_dimension=1 if nb else 0, half_branches=halves, type=typ, order=order, min_order=m_min,
                cone_lines=lines, cone_order=cone_order, cone_dimension=1 if nb else 0, d=d, sequence=seq)


def _form_scale(e: dict, m: int) -> float:
    return max(abs(float(c)) for mm, c in e.items() if sum(mm) == m)
