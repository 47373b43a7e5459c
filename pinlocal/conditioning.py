"""How close was the rank decision?  Singular values, margin, distance to the nearest lower rank.

All quantities refer to the dimensionless Jacobian (:mod:`pinlocal.units`): joint space is
(rad, characteristic lengths).

* ``singular_values``: of ``J(q0)`` (seed eq. J), descending.
* ``rank_margin``: ``(sigma_r / sigma_1) / tol`` with ``r`` the rank decided (floating models;
  ``None`` for exact ones, whose rank is exact): how far the smallest kept singular value is
  above the rank tolerance.  ``< 10`` means the decision was close.
* ``nearest_singular``: an estimate of the distance from ``q0`` to the nearest configuration of
  ``V`` where ``rank J < r``.  First order, ``sigma_r / |grad_V sigma_r|`` (the gradient of
  ``sigma_r = u_r^T J v_r`` projected on the tangent space ``ker J`` of ``V``); refined by Newton on
  the rank-deficiency system ``{f(q) = I, sigma_r(J(q)) = 0}``: minimum-norm steps along ``V``
  followed by a projection onto the true ``V``.  Near a crossing ``sigma_r`` behaves like
  ``|t|`` along ``V``, which is linear on each side, so Newton lands in one or two steps.
  ``None`` when the iteration does not reach a configuration of lower rank within
  ``radius`` (``Tolerances.nearest_radius``, 1 rad / characteristic length by default): nothing
  singular nearby.

The derivative of ``J`` is exact: the column of joint ``j`` in loop ``l`` is the signed
screw ``S_j = s_j Ad_{G_j} Y_j`` (seed eq. Si) and ``dS_j / dq_k = [S_k, S_j]`` for ``k`` before
``j`` in the loop, ``0`` otherwise (seed eq. dSk, first order); the gradient of
``u^T J v`` in ``q_k`` is therefore ``u_l^T [S_k, sum_{j after k} v_j S_j]`` (one suffix sum per loop).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .linalg import numerical_rank, singular_values
from .mechanism import Mechanism
from .continuation import LoopClosure, correct
from .tolerances import DEFAULT_TOLERANCES

__all__ = ["Conditioning", "conditioning", "sigma_gradient", "nearest_lower_rank"]


@dataclass(frozen=True)
class Conditioning:
    """The ``conditioning`` document of an analysis (module docstring).

    Attributes
    ----------
    singular_values : ndarray
        Of the dimensionless ``J(q0)``, descending; length ``min(6 gamma, n)``.
    rank_margin : float or None
    nearest_singular : float or None
        Estimated joint-space distance (dimensionless) to a configuration of ``V`` of lower rank.
    nearest_point : ndarray of shape (n,) or None
        That configuration (dimensionless joint values), for checks and plots.
    first_order : float or None
        The first-order estimate ``sigma_r / |grad_V sigma_r|`` before the Newton refinement.
    """

    singular_values: np.ndarray
    rank_margin: float | None
    nearest_singular: float | None
    nearest_point: np.ndarray | None = field(default=None, compare=False)
    first_order: float | None = None

    def json(self) -> dict:
        return {"singular_values": [float(s) for s in self.singular_values],
                "rank_margin": None if self.rank_margin is None else float(self.rank_margin),
                "nearest_singular": None if self.nearest_singular is None else float(self.nearest_singular)}


def sigma_gradient(mech: Mechanism, q: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Gradient in ``q`` of ``u^T J(q) v`` (exact, module docstring); ``u`` shape ``(6 gamma,)``, ``v`` ``(n,)``."""
    grad = np.zeros(mech.n)
    for l, loop in enumerate(mech.loops):
        S = mech.loop_screws(l, q)                                   # (m, 6), signed
        if len(S) < 2:
            continue
        ul = u[6 * l:6 * l + 6]
        coef = v[list(loop.joints)]
        suffix = np.cumsum((coef[:, None] * S)[::-1], axis=0)[::-1]  # suffix[k] = sum_{j >= k} v_j S_j
        X, Y = S[:-1], suffix[1:]
        # [X, Y] = (wX x wY; wX x vY - wY x vX), all rows at once
        br = np.hstack([np.cross(X[:, :3], Y[:, :3]),
                        np.cross(X[:, :3], Y[:, 3:]) - np.cross(Y[:, :3], X[:, 3:])])
        np.add.at(grad, list(loop.joints[:-1]), br @ ul)
    return grad


def _svd(J: np.ndarray):
    U, s, Vt = np.linalg.svd(J, full_matrices=True)
    return U, s, Vt


def nearest_lower_rank(mech: Mechanism, q0: np.ndarray, r: int, tol: float, *, radius: float | None = None,
                       max_iter: int = 30) -> tuple[float | None, np.ndarray | None, float | None]:
    """Newton on ``{f(q) = I, sigma_r(J(q)) = 0}`` from ``q0`` (module docstring).

    Returns
    -------
    (distance or None, point or None, first-order estimate or None)
    """
    radius = DEFAULT_TOLERANCES.nearest_radius if radius is None else float(radius)
    if r <= 0 or mech.n == 0:
        return None, None, None
    system = LoopClosure.at(mech, q0)
    x = np.zeros(mech.n)
    first = None
    for _ in range(max_iter):
        q = q0 + x
        U, s, Vt = _svd(mech.jacobian(q))
        if s[0] == 0.0 or len(s) < r:
            return None, None, first
        if numerical_rank(None, tol, s=s) < r:
            return float(np.linalg.norm(x)), q, first
        g = sigma_gradient(mech, q, U[:, r - 1], Vt[r - 1])
        N = Vt[r:]                                                    # tangent space of V at q (rank r)
        gt = N.T @ (N @ g)
        gn = float(gt @ gt)
        if not gn > 0.0:
            return None, None, first
        step = -s[r - 1] * gt / gn
        if first is None:
            first = float(np.linalg.norm(step))
        if np.linalg.norm(x + step) > radius:      # first order: nothing of lower rank nearby
            return None, None, first
        xn, _, ok = correct(system, x + step)
        if not ok or not np.linalg.norm(xn) <= radius:
            return None, None, first
        if np.linalg.norm(xn - x) <= 1e-15 * max(1.0, np.linalg.norm(x)):
            return None, None, first
        x = xn
    return None, None, first


def conditioning(mech: Mechanism, q: np.ndarray | None, rank: int, exact: bool, tol: float, *,
                 radius: float | None = None) -> Conditioning:
    """Conditioning of the rank decision at ``q`` (dimensionless mechanism, module docstring).

    ``radius``: the search for a configuration of lower rank stops at this distance
    (default ``Tolerances.nearest_radius``).
    """
    radius = DEFAULT_TOLERANCES.nearest_radius if radius is None else float(radius)
    qv = mech.configuration(q)
    J = mech.jacobian(qv)
    s = singular_values(J)
    if exact:
        s = s.copy()
        s[rank:] = 0.0           # the rank is exact: the remaining singular values are exactly zero
    margin = None
    if not exact and rank > 0 and s.size and s[0] > 0:
        margin = float(s[rank - 1] / s[0] / tol)
    dist, point, first = nearest_lower_rank(mech, qv, rank, tol, radius=radius)
    return Conditioning(s, margin, dist, point, first)
