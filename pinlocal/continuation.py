"""Continuation on the true configuration space V and on its approximations V^nu (below the analysis).

The package's one loop evaluator (:class:`LoopClosure`: residual and exact Jacobian of the true
loops), the corrector (:func:`correct`), curve tracing (:func:`trace`) and numerical half-branches
(:func:`half_branch_starts`).  Used by the analysis (numerical confirmation, conditioning), the
actuation and scan modules, assembly and the candidate motions of :mod:`pinlocal.motions`.

Everything here works in the displacement ``x = q - q0`` from the
configuration of interest and on a *constraint system* ``F(x) = 0`` with its
Jacobian:

* :class:`LoopClosure` -- the true constraints ``f_l(q0 + x) = I`` for all
  loops (seed eqs. fl, V): the entries of the top 3x4 block of ``f_l - I``,
  ``12 gamma`` equations.  Its Jacobian is exact: ``d f_l / d q_j =
  hat(s_j S_j(q)) f_l(q)`` (seed eq. Si, spatial screws), summed over the
  positions of joint ``j`` in loop ``l``.
* :class:`TruncatedSystem` -- the truncated Taylor system ``T_1 + ... + T_nu
  = 0`` of every loop (seed eqs. fTaylor, Vk), i.e. ``V^nu``; its
  polynomials come from the engine (:func:`pinlocal.expansion.expand`).

A curve germ leaving ``x = 0`` is traced by a predictor (a branch
parametrisation from the local analysis, a direction, or a point already on
the curve) followed by a Gauss-Newton / minimum-norm corrector constrained to
the hyperplane orthogonal to the predicted direction (pseudo-arclength
continuation); later steps predict along the projection of the last secant
onto the numerical kernel of ``dF``.  Every accepted point has residual
``max |F| <= tol * scale``; the residuals are returned with the points.

When no branch parametrisation is at hand, :func:`half_branch_starts` finds
the real half-branches numerically as the points of ``V ∩ S(0, rho)`` (a small
sphere around ``q0``, searched from directions of ``ker J``): each half-branch
of a curve germ crosses a small sphere exactly once.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .errors import ModelError
from .expansion import expand
from .linalg import kernel_basis
from .mechanism import Mechanism
from .tolerances import DEFAULT_TOLERANCES, Tolerances

__all__ = ["LoopClosure", "TruncatedSystem", "Trace", "Predictor", "correct", "trace",
           "trace_branch", "trace_truncated", "half_branch_starts", "kernel_basis", "DEFAULT_TOL"]

DEFAULT_TOL = DEFAULT_TOLERANCES.residual   # residual tolerance, relative to the screw scale
_RCOND = 1e-12           # cut-off of the minimum-norm least-squares corrector (not a decision)


# --------------------------------------------------------------------------
# constraint systems
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class LoopClosure:
    """True loop constraints ``f_l(q0 + x) = I`` (seed eqs. fl, V) in the displacement ``x``.

    The one numerical loop evaluator of the package (assembly, continuation, plots, scans and
    the analysis' curve checks use it).  Position ``k`` of loop ``l`` is the factor
    ``exp(q_{v_k} hat(Z_k))`` with the signed reference screws ``Z_k`` of
    :meth:`Mechanism.loop_reference_screws` (mimic joints included, by the chain rule); the
    products are :meth:`Mechanism.loop_chain` (closed-form exponentials of
    :func:`pinlocal.screws.exp_screws`, factors cached on the mechanism).

    Attributes
    ----------
    mechanism : Mechanism
    q0 : ndarray of shape (n,)
    """

    mechanism: Mechanism
    q0: np.ndarray

    @classmethod
    def at(cls, mechanism: Mechanism, q: Sequence[float] | None = None) -> "LoopClosure":
        m = mechanism.substituted() if mechanism.parameters else mechanism
        return cls(m, m.configuration(q).copy())

    def __post_init__(self) -> None:
        m = self.mechanism
        object.__setattr__(self, "_Z", [m.loop_screw_array(l) for l in range(m.gamma)])
        object.__setattr__(self, "_var", [np.array(lp.joints, dtype=np.int64) for lp in m.loops])
        Y = m.screw_array()
        object.__setattr__(self, "_scale", max([1.0] + ([float(np.max(np.abs(Y)))] if Y.size else [])))

    @property
    def n(self) -> int:
        return self.mechanism.n

    @property
    def scale(self) -> float:
        """Largest screw entry (at least 1): residuals of translations scale with it."""
        return self._scale

    def evaluate(self, x: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Residual (top 3x4 blocks of ``f_l(q0 + x) - I``, shape ``(12 gamma,)``) and its exact Jacobian (``(12 gamma, n)``).

        Column ``j`` of the Jacobian is the top 3x4 block of ``hat(Z_k(q)) f_l(q)`` summed over the
        positions ``k`` of joint ``j`` in loop ``l``, ``Z_k(q) = Ad_{G_k} Z_k`` (seed eq. Si).
        """
        q = self.q0 + np.asarray(x, dtype=float)
        m = self.mechanism
        r = np.zeros(12 * m.gamma)
        out = np.zeros((12 * m.gamma, m.n)) if jacobian else None
        for l in range(m.gamma):
            f, pre = m.loop_chain(l, q)
            r[12 * l:12 * l + 12] = (f - np.eye(4))[:3, :].ravel()
            P = len(pre)
            if not jacobian or P == 0:
                continue
            Z = self._Z[l]
            # Z_k(q) = Ad_{G_k} Z_k: w = R w_k, v = R v_k + p x w; column block hat(Z_k(q)) f
            R, p = pre[:, :3, :3], pre[:, :3, 3]
            w = np.einsum("pij,pj->pi", R, Z[:, :3])
            v = np.einsum("pij,pj->pi", R, Z[:, 3:]) + np.cross(p, w)
            Wm = np.zeros((P, 3, 3))
            Wm[:, 0, 1], Wm[:, 0, 2], Wm[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
            Wm[:, 1, 0], Wm[:, 2, 0], Wm[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
            blk = np.empty((P, 3, 4))
            blk[:, :, :3] = Wm @ f[:3, :3]
            blk[:, :, 3] = np.einsum("pij,j->pi", Wm, f[:3, 3]) + v
            np.add.at(out[12 * l:12 * l + 12].T, self._var[l], blk.reshape(P, 12))
        return r, out

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Top 3x4 blocks of ``f_l(q0 + x) - I``, stacked; shape ``(12 gamma,)``."""
        return self.evaluate(x, jacobian=False)[0]

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Exact Jacobian of :meth:`residual`; shape ``(12 gamma, n)``."""
        return self.evaluate(x)[1]


@dataclass(frozen=True)
class TruncatedSystem:
    """The truncated Taylor system ``sum_{k<=nu} T_k(x) = 0`` of all loops: ``V^nu`` (seed eq. Vk).

    Stored as monomial exponents ``E`` (shape ``(T, n)``) and coefficients
    ``C`` (shape ``(T, 12 gamma)``): ``F(x) = C^T x^E``.
    """

    exponents: np.ndarray
    coefficients: np.ndarray
    order: int
    scale: float = 1.0

    @classmethod
    def from_mechanism(cls, mechanism: Mechanism, order: int, q: Sequence[float] | None = None
                       ) -> "TruncatedSystem":
        """Floating polynomials of ``T_1 + ... + T_order`` from the engine (exact models converted to floats)."""
        e = expand(mechanism, order, q=q, exact=False)
        n = mechanism.n
        index: dict[tuple[int, ...], int] = {}
        rows: list[tuple[int, int, float]] = []
        for l, loop in enumerate(e.loops):
            S = e.partial_sum(l, order)
            for a in range(3):
                for b in range(4):
                    for expo, c in e.ring.terms(S[a][b], loop.joints):
                        t = index.setdefault(tuple(expo), len(index))
                        rows.append((t, 12 * l + 4 * a + b, c))
        E = np.array(list(index.keys()), dtype=np.int64).reshape(-1, n)
        C = np.zeros((len(index), 12 * mechanism.gamma))
        for t, r, c in rows:
            C[t, r] += c
        return cls(E, C, order, LoopClosure.at(mechanism, q).scale)

    @property
    def n(self) -> int:
        return self.exponents.shape[1]

    def _monomials(self, x: np.ndarray, E: np.ndarray) -> np.ndarray:
        return np.prod(np.asarray(x, dtype=float)[None, :] ** E, axis=1)

    def residual(self, x: np.ndarray) -> np.ndarray:
        return self.coefficients.T @ self._monomials(x, self.exponents)

    def evaluate(self, x: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        return self.residual(x), (self.jacobian(x) if jacobian else None)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        E = self.exponents
        out = np.zeros((self.coefficients.shape[1], self.n))
        for i in range(self.n):
            has = E[:, i] > 0
            if not np.any(has):
                continue
            Ei = E[has].copy()
            Ei[:, i] -= 1
            out[:, i] = self.coefficients[has].T @ (E[has, i] * self._monomials(x, Ei))
        return out


# --------------------------------------------------------------------------
# corrector and kernel
# --------------------------------------------------------------------------

def correct(system, x: np.ndarray, *, normal: np.ndarray | None = None, offset: float = 0.0,
            sphere: float | None = None, tol: float = DEFAULT_TOL, max_iter: int = 40
            ) -> tuple[np.ndarray, float, bool]:
    """Gauss-Newton / minimum-norm corrector onto ``F(x) = 0``.

    Optional side conditions: the hyperplane ``normal . x = offset``
    (pseudo-arclength) or the sphere ``|x| = sphere``.

    Returns
    -------
    x : ndarray (n,)
    residual : float
        ``max |F(x)|`` (constraint part only).
    converged : bool
        ``residual <= tol * system.scale`` and the side condition holds to the same tolerance.
    """
    x = np.array(x, dtype=float)
    bound = tol * system.scale
    best, since = np.inf, 0
    for _ in range(max_iter):
        r, Jx = system.evaluate(x)
        rows, rhs = [Jx], [r]
        side = 0.0
        if normal is not None:
            side = float(normal @ x - offset)
            rows.append(normal[None, :])
            rhs.append(np.array([side]))
        if sphere is not None:
            side = float((x @ x - sphere ** 2) / (2 * sphere))
            rows.append(x[None, :] / sphere)
            rhs.append(np.array([side]))
        res = float(np.max(np.abs(r))) if r.size else 0.0
        if res <= bound and abs(side) <= bound:
            return x, res, True
        # Newton converges quadratically near a regular solution; a residual that
        # has not halved in 6 iterations means this start is not attracted to one
        if res + abs(side) < 0.5 * best:
            best, since = res + abs(side), 0
        else:
            since += 1
            if since >= 6:
                break
        dx = np.linalg.lstsq(np.vstack(rows), -np.concatenate(rhs), rcond=_RCOND)[0]
        if not np.all(np.isfinite(dx)):
            break
        x = x + dx
    r = system.residual(x)
    res = float(np.max(np.abs(r))) if r.size else 0.0
    side_ok = True
    if normal is not None:
        side_ok = abs(float(normal @ x - offset)) <= bound
    if sphere is not None:
        side_ok = abs(float(np.linalg.norm(x) - sphere)) <= bound
    return x, res, bool(res <= bound and side_ok)


# --------------------------------------------------------------------------
# tracing
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Trace:
    """A traced curve germ leaving ``x = 0``.

    Attributes
    ----------
    x : ndarray of shape (k + 1, n)
        Displacements from ``q0``; row 0 is ``0`` (the configuration of interest itself).
    residuals : ndarray of shape (k + 1,)
        ``max |F|`` at each row.
    complete : bool
        All requested steps were taken (otherwise the corrector failed or a bound was left).
    reason : str
        Why tracing stopped.
    """

    x: np.ndarray
    residuals: np.ndarray
    complete: bool
    reason: str = ""


Predictor = Callable[[float], np.ndarray]


def _as_predictor(start: Predictor | np.ndarray) -> Predictor:
    if callable(start):
        return start
    d = np.asarray(start, dtype=float)
    nd = float(np.linalg.norm(d))
    if nd == 0:
        raise ModelError("trace: zero start direction")
    return lambda s: d * (s / nd)


def trace(system, start: Predictor | np.ndarray, *, steps: int = 24, step_size: float = 0.02,
          tol: float = DEFAULT_TOL, inside: Callable[[np.ndarray], bool] | None = None,
          tols: Tolerances = DEFAULT_TOLERANCES) -> Trace:
    """Trace the curve of ``F = 0`` leaving ``x = 0`` along a half-branch.

    Parameters
    ----------
    system : LoopClosure | TruncatedSystem
    start : callable ``s -> x`` or ndarray (n,)
        Predictor of the half-branch: a parametrisation ``x(s)``, ``s > 0`` (e.g.
        ``Branch.predict`` of the local analysis), or a direction (then ``x(s) = s d/|d|``).
    steps : int
        Number of points after ``x = 0``.
    step_size : float
        Nominal distance between consecutive points (joint-space norm).
    tol : float
        Residual tolerance relative to ``system.scale``.
    tols : Tolerances
        ``tangent_zero``: when tracing stops for want of a tangent direction.
    inside : callable, optional
        Stop (``complete=False``, reason "left window") at the first point for which it is False.

    Returns
    -------
    Trace
    """
    predictor = _as_predictor(start)
    n = system.n
    pts = [np.zeros(n)]
    res = [float(np.max(np.abs(system.residual(np.zeros(n))))) if system.residual(np.zeros(n)).size else 0.0]
    # first step: from the branch's own predictor, hyperplane orthogonal to it
    h = step_size
    first = None
    for _ in range(8):
        xp = np.asarray(predictor(h), dtype=float)
        nx = float(np.linalg.norm(xp))
        if nx == 0 or not np.all(np.isfinite(xp)):
            h /= 2
            continue
        if abs(nx - h) > 0.05 * h:
            # the branch parameter need not be arclength: aim at |x| = h (|x| ~ s to first order)
            xp = np.asarray(predictor(h * h / nx), dtype=float)
            nx = float(np.linalg.norm(xp))
            if nx == 0 or not np.all(np.isfinite(xp)):
                h /= 2
                continue
        t = xp / nx
        x, r, ok = correct(system, xp, normal=t, offset=nx, tol=tol)
        if ok and np.linalg.norm(x) > 0.5 * nx and float(x @ xp) > 0.7 * nx * np.linalg.norm(x):
            first = (x, r)
            break
        h /= 2
    if first is None:
        return Trace(np.array(pts), np.array(res), False, "corrector failed at the first step")
    pts.append(first[0])
    res.append(first[1])
    if inside is not None and not inside(first[0]):
        return Trace(np.array(pts), np.array(res), False, "left window")
    h = step_size
    while len(pts) <= steps:
        x0 = pts[-1]
        sec = x0 - pts[-2]
        N = kernel_basis(system.jacobian(x0))
        t = N @ (N.T @ sec) if N.shape[1] else np.zeros(n)
        if np.linalg.norm(t) < tols.tangent_zero * max(1.0, np.linalg.norm(sec)):
            return Trace(np.array(pts), np.array(res), False, "no tangent direction (isolated or singular point)")
        t = t / np.linalg.norm(t)
        accepted = False
        hh = h
        for _ in range(7):
            xp = x0 + hh * t
            x, r, ok = correct(system, xp, normal=t, offset=float(t @ xp), tol=tol)
            step = x - x0
            ns = float(np.linalg.norm(step))
            if ok and 0.3 * hh < ns < 2.0 * hh and float(step @ t) > 0.8 * ns:
                accepted = True
                break
            hh /= 2
        if not accepted:
            return Trace(np.array(pts), np.array(res), False, "corrector failed")
        pts.append(x)
        res.append(r)
        if inside is not None and not inside(x):
            return Trace(np.array(pts), np.array(res), False, "left window")
    return Trace(np.array(pts), np.array(res), True, "steps done")


def trace_branch(mechanism: Mechanism, q0: Sequence[float] | None, start: Predictor | np.ndarray, *,
                 steps: int = 24, step_size: float = 0.02, tol: float = DEFAULT_TOL) -> np.ndarray:
    """Configurations along a half-branch of the TRUE c-space V leaving ``q0``.

    Parameters
    ----------
    mechanism : Mechanism
    q0 : array_like (n,) or None
        A closed configuration (``None``: the mechanism's ``q0``).
    start : callable ``s -> x`` or ndarray (n,)
        Predictor of the half-branch in displacements (``Branch.predict``) or a direction.
    steps, step_size, tol
        As in :func:`trace`.

    Returns
    -------
    ndarray of shape (k + 1, n)
        Joint configurations ``q``; row 0 is ``q0``; ``k = steps`` unless the corrector failed
        (then fewer rows).  Every row closes all loops to ``tol * scale``
        (``Mechanism.closure_residual``).

    Raises
    ------
    NotClosedError
        When ``q0`` does not close the loops.
    """
    system = LoopClosure.at(mechanism, q0)
    system.mechanism.require_closed(system.q0)
    tr = trace(system, start, steps=steps, step_size=step_size, tol=tol)
    return system.q0[None, :] + tr.x


def trace_truncated(mechanism: Mechanism, order: int, start: Predictor | np.ndarray, *,
                    q: Sequence[float] | None = None, steps: int = 24, step_size: float = 0.02,
                    tol: float = DEFAULT_TOL, inside: Callable[[np.ndarray], bool] | None = None) -> Trace:
    """Trace a half-branch of ``V^order`` (truncated Taylor system, seed eq. Vk) leaving 0; displacements."""
    return trace(TruncatedSystem.from_mechanism(mechanism, order, q), start, steps=steps,
                 step_size=step_size, tol=tol, inside=inside)


# --------------------------------------------------------------------------
# numerical half-branches
# --------------------------------------------------------------------------

def _sphere_directions(d: int, samples: int) -> np.ndarray:
    if d == 1:
        return np.array([[1.0], [-1.0]])
    if d == 2:
        a = (np.arange(samples) + 0.5) * 2 * np.pi / samples
        return np.stack([np.cos(a), np.sin(a)], axis=1)
    rng = np.random.default_rng(0)    # deterministic: results must not depend on the run
    u = rng.standard_normal((samples * d, d))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def half_branch_starts(system, radius: float, *, samples: int = 32, tol: float = DEFAULT_TOL,
                       max_points: int | None = None, tols: Tolerances = DEFAULT_TOLERANCES) -> np.ndarray:
    """Points of ``{F = 0} ∩ {|x| = radius}`` found from directions of ``ker dF(0)``.

    For a curve germ at 0 and a small radius each real half-branch crosses the
    sphere once, so the points are in one-to-one correspondence with the
    half-branches.  Starting points ``radius * N u`` for ``u`` on the unit
    sphere of the kernel (``samples`` angles in 2D, ``samples * d`` random
    unit vectors with a fixed seed otherwise) are corrected onto the sphere.

    Returns
    -------
    ndarray of shape (h, n)
        Distinct points (closer than ``tols.same_point * radius`` counts as one), sorted by
        their first non-zero coordinate pattern for a deterministic order.
        With more than ``max_points`` distinct points (a higher-dimensional
        germ) it stops early and returns what it has.
    """
    N = kernel_basis(system.jacobian(np.zeros(system.n)))
    d = N.shape[1]
    if d == 0:
        return np.zeros((0, system.n))
    found: list[np.ndarray] = []
    for u in _sphere_directions(d, samples):
        x, _, ok = correct(system, radius * (N @ u), sphere=radius, tol=tol)
        if not ok:
            continue
        if all(np.linalg.norm(x - y) > tols.same_point * radius for y in found):
            found.append(x)
            if max_points is not None and len(found) > max_points:
                break
    if not found:
        return np.zeros((0, system.n))
    P = np.array(found)
    order = np.lexsort(np.round(P / radius, 6).T[::-1])
    return P[order]
