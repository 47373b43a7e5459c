"""Singularity monitors along a path and the location of their events (``pinlocal scan``).

Monitored matrices at a closed configuration ``q`` (all made dimensionless with the model's
characteristic length (README: "Units"): rows ``v / L``, prismatic columns ``* L``):

* ``"J"`` -- the constraint Jacobian ``J(q)`` (seed eq. J), ``6 gamma x n``: a rank drop below its
  generic value on the path is a constraint / kinematic singularity (bifurcations among them);
* ``"passive"`` -- ``J`` restricted to the non-input joints (inputs locked): a rank drop is an
  increase of the passive mobility, a type II (parallel) singularity;
* ``"output"`` -- ``[J; O(q)]`` with ``O`` the twists of the output bodies
  (:func:`pinlocal.actuation.output_jacobian`): ``ker [J; O]`` are the
  motions with the outputs fixed, so a rank drop is a type I (serial) singularity;
* ``"drive"`` -- ``J`` restricted to the non-driven joints: a rank drop is a turning point (fold)
  of the driven variables, where the path cannot be continued with the drive advancing.

Test functions.  For a matrix ``M`` of generic rank ``rho`` with the singular frames ``L``
(``m x rho``) and ``R`` (``c x rho``) frozen at an accepted point ``a``, ``tau(t) = det(L^T M(q(t))
R)`` is positive at ``a`` and changes sign where ``sigma_rho`` crosses zero transversally.
Location: bisection on the sign of ``tau`` (``q(t)`` from the series predictor at ``a`` and the
corrector), then Newton on the rank-deficiency system ``M(q(t)) R v = 0, |v| = 1`` in ``(t, v)``.
Folds are located by Newton on the extended system ``f(q) = I, q_D = d(t), J_P(q) v = 0,
|v| = 1`` in ``(q, t, v)`` (regular at a quadratic fold).  An event is reported only when the
rank-deficiency system is solved: the numerical rank (shared routine, reported tolerance) of the
monitored matrix at the located point is below its generic value.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..actuation import output_jacobian, resolve_outputs
from ..linalg import rank_and_singular_values
from ..mechanism import Mechanism

__all__ = ["characteristic_length", "Monitors", "numerical_rank", "frames", "tau", "locate_rank_drop",
           "locate_fold", "locate_dip", "locate_touch", "path_tangent", "tau_slopes", "touch_candidate",
           "newton_extended"]

T_TOL = 1e-9                 # required accuracy of located events in the path parameter


def numerical_rank(M: np.ndarray, tol: float) -> tuple[int, np.ndarray]:
    """Rank and singular values (descending) of ``M`` (:func:`pinlocal.linalg.rank_and_singular_values`)."""
    return rank_and_singular_values(M, tol)


def characteristic_length(mechanism: Mechanism) -> float:
    """RMS distance of the joint axes' reference points from their centroid (1 if degenerate).

    The point of a revolute/helical axis is its foot from the origin, ``w x v / |w|^2``; prismatic
    joints have no point.
    """
    Y = mechanism.screw_array()
    pts = []
    for y in Y:
        w, v = y[:3], y[3:]
        nw = float(w @ w)
        if nw > 0:
            pts.append(np.cross(w, v) / nw)
    if len(pts) < 2:
        return 1.0
    P = np.array(pts)
    L = float(np.sqrt(np.mean(np.sum((P - P.mean(axis=0)) ** 2, axis=1))))
    return L if L > 0 else 1.0


# --------------------------------------------------------------------------- monitors

@dataclass(frozen=True)
class Monitors:
    """The matrices watched along a path (module docstring) for one mechanism, inputs and outputs.

    Attributes
    ----------
    inputs, drive : tuple of int
        Input joints (locked for ``"passive"``) and driven joints (locked for ``"drive"``).
    length : float
        Characteristic length used to make ``J`` dimensionless.
    """

    mechanism: Mechanism
    inputs: tuple[int, ...]
    drive: tuple[int, ...]
    outputs: tuple[str, ...] = ()
    tol: float = 1e-9

    def __post_init__(self) -> None:
        m = self.mechanism
        Y = m.screw_array()
        L = characteristic_length(m)
        col = np.array([L if float(y[:3] @ y[:3]) == 0 and float(y[3:] @ y[3:]) > 0 else 1.0 for y in Y])
        object.__setattr__(self, "length", L)
        object.__setattr__(self, "_Y", Y)
        object.__setattr__(self, "_col", col)
        object.__setattr__(self, "_outputs", resolve_outputs(m, self.outputs) if self.outputs else ())

    @property
    def names(self) -> tuple[str, ...]:
        return ("J", "passive", "output", "drive") if self.outputs else ("J", "passive", "drive")

    def jacobian(self, system, q: np.ndarray) -> np.ndarray:
        """Dimensionless screw Jacobian at a closed ``q`` from the loop evaluator's exact derivative.

        The evaluator's column ``j`` is the top 3x4 block of ``hat(s_j S_j) f_l``; at ``f_l = I``
        its skew part is ``w`` and its last column ``v`` (seed eq. Si).
        """
        A = system.jacobian(q)
        g = self.mechanism.gamma
        J = np.zeros((6 * g, self.mechanism.n))
        for l in range(g):
            B = A[12 * l:12 * l + 12].reshape(3, 4, -1)
            J[6 * l + 0] = B[2, 1]
            J[6 * l + 1] = B[0, 2]
            J[6 * l + 2] = B[1, 0]
            J[6 * l + 3:6 * l + 6] = B[:, 3] / self.length
        return J * self._col[None, :]

    def matrices(self, system, q: np.ndarray) -> dict[str, np.ndarray]:
        J = self.jacobian(system, q)
        n = self.mechanism.n
        free_in = [j for j in range(n) if j not in self.inputs]
        free_dr = [j for j in range(n) if j not in self.drive]
        out = {"J": J, "passive": J[:, free_in], "drive": J[:, free_dr]}
        if self.outputs:
            # output twists (omega first, world frame; actuation.output_jacobian), v rows / L
            O = output_jacobian(self.mechanism, self._outputs, q).copy()
            for b in range(O.shape[0] // 6):
                O[6 * b + 3:6 * b + 6] /= self.length
            out["output"] = np.vstack([J, O * self._col[None, :]])
        return out

    def ranks(self, system, q: np.ndarray) -> dict[str, tuple[int, np.ndarray]]:
        return {k: numerical_rank(M, self.tol) for k, M in self.matrices(system, q).items()}


def frames(M: np.ndarray, rho: int) -> tuple[np.ndarray, np.ndarray]:
    """Leading ``rho`` left and right singular vectors of ``M``: ``(m, rho)``, ``(c, rho)``."""
    U, _, Vt = np.linalg.svd(M, full_matrices=False)
    return U[:, :rho], Vt[:rho].T


def tau(M: np.ndarray, L: np.ndarray, R: np.ndarray) -> float:
    """Test function ``det(L^T M R)`` (positive at the point where the frames were taken)."""
    if L.shape[1] == 0:
        return 1.0
    return float(np.linalg.det(L.T @ M @ R))


def sigma_restricted(M: np.ndarray, R: np.ndarray) -> float:
    """Smallest singular value of ``M R`` (the generic kernel removed), relative to ``|M|_2``."""
    if R.shape[1] == 0:
        return 1.0
    s = np.linalg.svd(M @ R, compute_uv=False)
    top = max(float(np.linalg.norm(M, 2)), 1e-300)
    return float(s[-1]) / top


# --------------------------------------------------------------------------- location

@dataclass(frozen=True)
class Located:
    """A located event: ``t``, closed ``q``, monitor name and ``sigma`` (relative) at the point."""

    t: float
    q: np.ndarray
    monitor: str
    sigma: float
    converged: bool


def locate_rank_drop(tracker, monitors: Monitors, name: str, pred, t_a: float, t_b: float,
                     L: np.ndarray, R: np.ndarray) -> Located | None:
    """Bisection on ``tau`` in ``[t_a, t_b]``, then Newton on ``M(q(t)) R v = 0, |v| = 1``.

    ``pred`` is the series predictor at the bracket's left end (``tracker.point_at`` gives q(t)).
    Returns ``None`` when no closed configuration with a rank drop is found.
    """
    system = tracker.system

    def q_of(t: float) -> np.ndarray | None:
        # near a branch point the corrector converges only linearly: a small residual is enough
        # for the sign test, the extended Newton step below polishes the final point
        q, ok = tracker.point_at(pred, t)
        return q if ok or tracker.residual(q) <= 1e-8 * system.scale else None

    def M_of(q: np.ndarray) -> np.ndarray:
        return monitors.matrices(system, q)[name]

    lo, hi = t_a, t_b
    q_hi = q_of(hi)
    if q_hi is None:
        return None
    s_hi = np.sign(tau(M_of(q_hi), L, R))
    q = q_hi
    # bisection to a bracket of 1e-4 of the step: close enough for Newton, and away from the
    # immediate neighbourhood of a branch point where the corrector becomes slow
    while hi - lo > 1e-4 * abs(t_b - t_a):
        mid = 0.5 * (lo + hi)
        qm = q_of(mid)
        if qm is None:
            break
        if np.sign(tau(M_of(qm), L, R)) == s_hi:
            hi, q = mid, qm
        else:
            lo = mid
    t = hi
    MR = M_of(q) @ R
    v = np.linalg.svd(MR)[2][-1]
    converged = False
    for _ in range(20):
        h = 1e-6
        qp, qm = q_of(t + h), q_of(t - h)
        if qp is None or qm is None:
            break
        dMR = (M_of(qp) - M_of(qm)) @ R / (2 * h)
        G = np.concatenate([MR @ v, [(v @ v - 1) / 2]])
        A = np.zeros((G.size, 1 + v.size))
        A[:-1, 0] = dMR @ v
        A[:-1, 1:] = MR
        A[-1, 1:] = v
        step = np.linalg.lstsq(A, -G, rcond=1e-14)[0]
        t_new = float(np.clip(t + step[0], t_a, t_b))
        q_new = q_of(t_new)
        if q_new is None:
            break
        dt = abs(t_new - t)
        t, q, v = t_new, q_new, v + step[1:]
        MR = M_of(q) @ R
        if dt < 1e-2 * T_TOL:
            converged = True
            break
    # polish in (q, t, v) with the frame re-taken at the point: the generic kernel there is then
    # exactly orthogonal to span(R), so M R v = 0 means a true rank drop, not a rotated kernel
    rho = R.shape[1]
    R_loc = frames(M_of(q), rho)[1]
    qe, te, ok = newton_extended(tracker, monitors, name, q, t, R_loc, (t_a, t_b))
    if ok and sigma_restricted(M_of(qe), R_loc) < sigma_restricted(M_of(q), R_loc):
        q, t, converged, R = qe, te, True, R_loc
    M = M_of(q)
    r, _ = numerical_rank(M, monitors.tol)
    if r >= rho:
        return None
    return Located(t, q, name, sigma_restricted(M, R), converged)


def newton_extended(tracker, monitors: Monitors, name: str, q: np.ndarray, t: float, R: np.ndarray,
                    t_range: tuple[float, float], v: np.ndarray | None = None, max_iter: int = 40
                    ) -> tuple[np.ndarray, float, bool]:
    """Gauss-Newton on ``f(q) = I, q_D = d(t), M(q) R v = 0, |v| = 1`` in ``(q, t, v)``.

    ``M`` is monitor ``name`` (dimensionless); its derivative in ``q`` by central differences of the
    exact matrices.  At a quadratic fold (``"drive"``) and at a simple rank drop the system is
    regular at its solution (quadratic convergence).  Returns ``(q, t, converged)``.
    """
    system = tracker.system
    D = list(tracker.drive.joints)
    n = monitors.mechanism.n
    q = np.array(q, dtype=float)
    t = float(t)
    if v is None:
        v = np.linalg.svd(monitors.matrices(system, q)[name] @ R)[2][-1]
    scale = system.scale
    lo, hi = t_range
    for _ in range(max_iter):
        r, A = system.evaluate(q)
        MR = monitors.matrices(system, q)[name] @ R
        G = np.concatenate([r, q[D] - tracker.drive.at(t), MR @ v, [(v @ v - 1) / 2]])
        H = np.zeros((MR.shape[0], n))
        h = 1e-6
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            H[:, j] = ((monitors.matrices(system, q + e)[name] - monitors.matrices(system, q - e)[name])
                       @ R @ v) / (2 * h)
        m1, k = r.size, len(D)
        Jac = np.zeros((G.size, n + 1 + v.size))
        Jac[:m1, :n] = A
        Jac[m1:m1 + k, D] = np.eye(k)
        Jac[m1:m1 + k, n] = -tracker.drive.rate(min(max(t, 0.0), tracker.drive.samples - 1))
        Jac[m1 + k:m1 + k + MR.shape[0], :n] = H
        Jac[m1 + k:m1 + k + MR.shape[0], n + 1:] = MR
        Jac[-1, n + 1:] = v
        step = np.linalg.lstsq(Jac, -G, rcond=1e-14)[0]
        if not np.all(np.isfinite(step)):
            return q, t, False
        q = q + step[:n]
        t = t + float(step[n])
        v = v + step[n + 1:]
        if not (lo - 1e-6 <= t <= hi + 1e-6):
            return q, t, False
        if abs(step[n]) < 1e-2 * T_TOL and float(np.max(np.abs(system.residual(q)))) < 1e-12 * scale:
            return q, t, True
    return q, t, False


def _golden_min(f, a: float, b: float, tol: float) -> tuple[float, float, object]:
    """Golden-section minimum of ``f(t) -> (value, payload)`` on ``[a, b]``: ``(t, value, payload)``."""
    g = (np.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    (fc, pc), (fd, pd) = f(c), f(d)
    while b - a > tol:
        if fc < fd:
            b, d, fd, pd = d, c, fc, pc
            c = b - g * (b - a)
            fc, pc = f(c)
        else:
            a, c, fc, pc = c, d, fd, pd
            d = a + g * (b - a)
            fd, pd = f(d)
    return (c, fc, pc) if fc < fd else (d, fd, pd)


def locate_dip(tracker, monitors: Monitors, name: str, segments: Sequence[tuple], rho: int,
               at: tuple[float, np.ndarray] | None = None, base: tuple[float, np.ndarray] | None = None
               ) -> Located | None:
    """A rank drop at a local minimum of ``sigma_rho`` without a sign change of the test function.

    (A double zero, two singular values vanishing together, or a self-motion.)  ``segments``:
    ``(pred, lo, hi)``, the bracket (its ends); ``at = (t, q)``: the accepted point of the dip, used
    directly when its rank is already deficient, else the start of :func:`newton_extended`; ``base``:
    the path point before the bracket, from which a golden-section search of ``sigma_rho / sigma_1``
    continues the path (step-controlled) when Newton does not converge.  Reported only when the
    numerical rank at the point is below ``rho``.
    """
    system = tracker.system

    def sigma(q: np.ndarray) -> float:
        _, s = numerical_rank(monitors.matrices(system, q)[name], monitors.tol)
        return float(s[rho - 1] / s[0]) if s.size >= rho and s[0] > 0 else 0.0

    best = (np.inf, None, None)
    lo = min(sg[1] for sg in segments)
    hi = max(sg[2] for sg in segments)
    if at is not None and sigma(at[1]) <= 10 * monitors.tol:
        best = (sigma(at[1]), at[0], at[1])
    elif at is not None:
        # Newton on the rank-deficiency system straight from the accepted point of the dip (on the
        # path): near a self-motion the corrector alone may slide off the path
        R = frames(monitors.matrices(system, at[1])[name], rho)[1]
        qe, te, ok = newton_extended(tracker, monitors, name, at[1], at[0], R, (lo, hi))
        if ok and sigma(qe) <= 10 * monitors.tol:
            best = (sigma(qe), te, qe)
    if best[2] is None and base is not None:
        # points of the path by the step-controlled continuation from the dip's left neighbour (a
        # bare predictor + corrector may slide along a near self-motion, off the path)
        t_base, q_base = base

        def f(t: float):
            pts, status = tracker.step(q_base, t_base, t, None)
            if status != "ok" or not pts:
                return np.inf, None
            return sigma(pts[-1][1]), pts[-1][1]
        t, val, q = _golden_min(f, lo, hi, T_TOL)
        if q is not None:
            best = (val, t, q)
    val, t, q = best
    if q is None or val > 1e-3:
        return None
    R = frames(monitors.matrices(system, q)[name], rho)[1]
    qe, te, ok = newton_extended(tracker, monitors, name, q, t, R, (lo, hi))
    if ok and sigma(qe) <= sigma(q):
        q, t = qe, te
    M = monitors.matrices(system, q)[name]
    if numerical_rank(M, monitors.tol)[0] >= rho:
        return None
    return Located(t, q, name, sigma_restricted(M, R), ok)


def locate_fold(tracker, monitors: Monitors, q_a: np.ndarray, t_a: float, t_max: float,
                R: np.ndarray) -> Located | None:
    """The turning point of the drive ahead of ``(q_a, t_a)``: :func:`newton_extended` on ``"drive"``.

    ``R`` (c x rho): the drive monitor's leading right singular vectors at the last regular point (the
    generic kernel -- idle motions with the driven joints fixed -- removed).  Returns the fold when
    Newton converges with ``t_a - 1e-6 <= t <= t_max``.
    """
    R = frames(monitors.matrices(tracker.system, q_a)["drive"], R.shape[1])[1]
    q, t, ok = newton_extended(tracker, monitors, "drive", q_a, t_a, R, (t_a, t_max))
    if not ok:
        return None
    q, ok = tracker.close_at(q, tracker.drive.at(t))
    if not ok:
        return None
    return Located(t, q, "drive", sigma_restricted(monitors.matrices(tracker.system, q)["drive"], R), True)


# --------------------------------------------------------------------------- touching zeros between points

def path_tangent(tracker, q: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """``dq/dt`` on ``V`` at a closed ``q`` with the drive moving at ``rate`` (least squares on the passive part)."""
    _, A = tracker.system.evaluate(q)
    D = list(tracker.drive.joints)
    P = tracker.passive
    dq = np.zeros(q.size)
    dq[D] = rate
    if P:
        dq[P] = np.linalg.lstsq(A[:, P], -A[:, D] @ rate, rcond=1e-13)[0]
    return dq


_FD_STEP = 1e-3      # central differences along the tangent, Richardson-extrapolated (error ~ h^4, rounding ~ eps / h)


def tau_slopes(tracker, monitors: Monitors, q: np.ndarray, rate: np.ndarray, frames_of: dict,
               names: Sequence[str], extrapolate: bool = True) -> dict[str, tuple[float, float]]:
    """``(tau, d tau / dt)`` of each monitor in ``names`` at a closed ``q``, with the frames ``frames_of[name]``.

    ``tau = det(L^T M R)`` (:func:`tau`) is a smooth function of ``t`` that vanishes where ``M`` loses
    rank.  Its derivative is ``D tau(q)[dq/dt]`` with the path tangent :func:`path_tangent` (the
    matrices are smooth functions of any ``q``, closed or not, so the chain rule needs no point of
    ``V`` but ``q``): central differences at ``h`` and ``2h`` along the tangent, Richardson-extrapolated
    (``extrapolate=False``: at ``h`` only, enough for the sign of the slope).  The generic kernel of ``M`` is
    outside ``span R``, so ``tau`` stays smooth and well scaled where ``sigma_rho`` meets the
    structural zeros of ``M`` (unlike the singular vectors of ``sigma_rho`` there).
    """
    system = tracker.system
    dq = path_tangent(tracker, q, rate)
    h = _FD_STEP / max(1.0, float(np.linalg.norm(dq)))
    M0 = monitors.matrices(system, q)
    Ms = {c: monitors.matrices(system, q + c * h * dq) for c in ((-2, -1, 1, 2) if extrapolate else (-1, 1))}
    out = {}
    for k in names:
        L, R = frames_of[k]
        f = {c: tau(Ms[c][k], L, R) for c in Ms}
        d1 = (f[1] - f[-1]) / (2 * h)
        if extrapolate:
            d1 = (4 * d1 - (f[2] - f[-2]) / (4 * h)) / 3       # Richardson: error O(h^4)
        out[k] = (tau(M0[k], L, R), d1)
    return out


def touch_candidate(f_a: float, df_a: float, f_b: float, df_b: float, dt: float, share: float = 0.25) -> bool:
    """Whether the test function ``f = tau`` (positive at both ends) may touch zero inside a step ``dt``.

    Needs a minimum inside (``df_a < 0 < df_b``) whose depth, predicted by the cubic Hermite model
    from the values and slopes at the two ends, is below ``share`` of the smaller end value (exact
    for the quadratic ``tau`` of a double zero: a singular value touching zero, or two vanishing
    together).
    """
    if not (df_a < 0 < df_b and f_a > 0 and f_b > 0):
        return False
    x = np.linspace(0.0, 1.0, 201)
    model = ((2 * x**3 - 3 * x**2 + 1) * f_a + (x**3 - 2 * x**2 + x) * dt * df_a
             + (-2 * x**3 + 3 * x**2) * f_b + (x**3 - x**2) * dt * df_b)
    return bool(model.min() < share * min(f_a, f_b))


def locate_touch(tracker, monitors: Monitors, name: str, pred, t_a: float, t_b: float, frames_ab: tuple,
                 rho: int, rate: np.ndarray) -> list[Located]:
    """Zeros of ``tau`` near its minimum inside ``[t_a, t_b]`` where its sign is the same at both ends.

    ``q(t)`` from the series predictor ``pred`` (at the step's start) and the corrector;
    ``frames_ab = (L, R)`` of the step's start.  The slope (:func:`tau_slopes`) has a simple root
    ``t_m`` at the minimum, found by Brent's method to ``1e-13`` in ``t``: at an even-order zero of
    ``tau`` (a double zero) that is the zero itself (the zero's value fixes ``t`` only to the square
    root of the rounding level, its slope to the rounding level).  When ``M`` keeps its rank at
    ``t_m`` and ``tau(t_m) < 0``, the sign
    changed twice inside the step (two simple zeros, e.g. a rank drop and a zero of ``tau`` where the
    frozen frames lose the range of ``M``): each is bracketed by ``t_m`` and located by Brent's method
    on ``tau``.  A zero is reported only when the numerical rank of the monitored matrix there is
    below ``rho``.
    """
    from scipy.optimize import brentq
    memo: dict[float, np.ndarray] = {}
    L, R = frames_ab

    def q_of(t: float) -> np.ndarray:
        if t not in memo:
            q, ok = tracker.point_at(pred, t)
            if not ok and tracker.residual(q) > 1e-9 * tracker.system.scale:
                raise ValueError("not closed")
            memo[t] = q
        return memo[t]

    def slope(t: float) -> float:
        return tau_slopes(tracker, monitors, q_of(t), rate, {name: frames_ab}, [name])[name][1]

    def tau_at(t: float) -> float:
        return tau(monitors.matrices(tracker.system, q_of(t))[name], L, R)

    xtol, rtol = 1e-13, 4 * np.finfo(float).eps
    try:
        t_m = float(brentq(slope, t_a, t_b, xtol=xtol, rtol=rtol))
        candidates = [t_m]
        deficient = numerical_rank(monitors.matrices(tracker.system, q_of(t_m))[name], monitors.tol)[0] < rho
        if not deficient and tau_at(t_m) < 0:
            candidates = [float(brentq(tau_at, t_a, t_m, xtol=xtol, rtol=rtol)),
                          float(brentq(tau_at, t_m, t_b, xtol=xtol, rtol=rtol))]
    except ValueError:
        return []
    out = []
    for t in candidates:
        q = q_of(t)
        M = monitors.matrices(tracker.system, q)[name]
        if numerical_rank(M, monitors.tol)[0] < rho:
            out.append(Located(t, q, name, sigma_restricted(M, R), True))
    return out
