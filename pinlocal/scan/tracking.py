"""Continuation of a closed configuration along a prescribed motion of some joints (``pinlocal scan``).

A *drive* prescribes the values ``q_D = d(t)`` of some joints ``D`` (the inputs, or any joints
named) at samples ``t = 0, 1, ..., N-1`` (piecewise linear in between).  The remaining joints
follow on the true configuration space ``V = {f_l(q) = I}``.  One step from a closed
configuration ``q_a`` at ``t_a`` to ``t_b``:

* **predictor** from the seed's expansion: the reduction :func:`pinlocal.local.reduce` at
  ``q_a`` (the engine :func:`pinlocal.expansion.expand` on truncated power series, implicit
  function theorem) gives the analytic parametrisation ``x(u)`` of ``V`` near ``q_a`` through
  degree ``K``; ``u`` is solved from ``x_D(u) = d(t_b) - q_{a,D}`` (Newton on the polynomial
  series).  This is the seed's closing remark: approximate solutions of the loop constraints
  along a specified motion from the higher-order expansion.
* **corrector** on the true loops (:func:`pinlocal.motions.correct` on
  :class:`pinlocal.motions.LoopClosure`) with ``q_D`` held at ``d(t_b)``.
* **step control**: the step is accepted only when the corrector converged, moved the
  prediction by less than ``predictor_tol`` times the step length (a corrector that lands on
  another assembly mode or branch moves it by O(1)), and the tangent kept its orientation.
  Otherwise the step is halved.  The order ``K`` adapts: raised (up to 8) when steps must be cut
  below the sample spacing, lowered (down to 2) when the predictor is far more accurate than needed.

What is guaranteed: every accepted configuration closes the loops to ``tol * scale``
(residuals kept) and lies on the branch continued from the start (predictor error below
``predictor_tol`` of the step).  A naive stepper (:func:`naive_newton_path`, Newton from the
previous sample) is given for comparison; it jumps branches on coarse samples.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..continuation import LoopClosure
from ..errors import ModelError, UnsupportedError
from ..local import reduce
from ..mechanism import Mechanism

__all__ = ["Drive", "SeriesPredictor", "PathTracker", "naive_newton_path", "ORDERS"]

ORDERS = (2, 3, 4, 6, 8)       # predictor orders the step control chooses from
_CORRECT_TOL = 1e-13           # residual tolerance of accepted points, relative to the screw scale


@dataclass(frozen=True)
class Drive:
    """Prescribed joint values along the path.

    Attributes
    ----------
    names : tuple of str
        Driven joints (model names).
    joints : tuple of int
        Their indices in the model's joint order.
    values : ndarray of shape (N, k)
        Absolute joint values at ``t = 0..N-1`` (``k = len(joints)``).
    """

    names: tuple[str, ...]
    joints: tuple[int, ...]
    values: np.ndarray

    @classmethod
    def from_table(cls, mechanism: Mechanism, names: Sequence[str], values: np.ndarray,
                   where: str = "path") -> "Drive":
        """A drive from joint names and an ``(N, k)`` table; unknown names raise :class:`ModelError`."""
        V = np.asarray(values, dtype=float)
        if V.ndim != 2 or V.shape[1] != len(names):
            raise ModelError(f"{where}: expected {len(names)} value(s) per sample")
        if V.shape[0] < 2:
            raise ModelError(f"{where}: a path needs at least 2 samples")
        if not np.all(np.isfinite(V)):
            raise ModelError(f"{where}: values must be finite numbers")
        idx = []
        for nm in names:
            try:
                idx.append(mechanism.joint_index(nm))
            except (KeyError, ValueError):
                raise ModelError(f"{where}: '{nm}' is not a joint of the model "
                                 f"(joints: {', '.join(mechanism.joint_names)})") from None
        if len(set(idx)) != len(idx):
            raise ModelError(f"{where}: a joint is named twice")
        return cls(tuple(names), tuple(idx), V)

    @property
    def samples(self) -> int:
        return int(self.values.shape[0])

    def at(self, t: float) -> np.ndarray:
        """Drive values at path parameter ``t`` (piecewise linear), shape ``(k,)``."""
        i = int(min(max(np.floor(t), 0), self.samples - 2))
        s = t - i
        return (1 - s) * self.values[i] + s * self.values[i + 1]

    def rate(self, t: float) -> np.ndarray:
        """``d'(t)`` on the segment containing ``t`` (left segment at a sample), shape ``(k,)``."""
        i = int(min(max(np.ceil(t) - 1, 0), self.samples - 2))
        return self.values[i + 1] - self.values[i]


# --------------------------------------------------------------------------- predictor

@dataclass
class SeriesPredictor:
    """``x(u)`` of :func:`pinlocal.local.reduce` at a closed ``q`` and the solve ``x_D(u) = delta``.

    Attributes
    ----------
    q : ndarray (n,)
    order : int
    drive : tuple of int
    """

    mechanism: Mechanism
    q: np.ndarray
    order: int
    drive: tuple[int, ...]
    tol: float = 1e-9
    _red: object = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self._red = reduce(self.mechanism, self.order, q=self.q, tol=self.tol)

    @property
    def kernel(self) -> np.ndarray:
        """Basis of ``ker J(q)`` (linear part of ``x(u)``), shape ``(n, d)``."""
        return self._red.kernel

    def x(self, u: np.ndarray) -> np.ndarray:
        return self._red.x_at(np.asarray(u, dtype=float))

    def solve(self, delta: np.ndarray, u0: np.ndarray | None = None) -> np.ndarray | None:
        """Displacement ``x`` on ``V^K`` with ``x_D = delta`` (Newton in ``u``); ``None`` if it fails."""
        D = list(self.drive)
        d = self._red.d
        if d == 0:
            return None
        K = self.kernel[D, :]
        u = np.linalg.lstsq(K, delta, rcond=1e-12)[0] if u0 is None else np.array(u0, dtype=float)
        scale = max(1.0, float(np.max(np.abs(delta))))
        for _ in range(30):
            x = self.x(u)
            r = x[D] - delta
            if float(np.max(np.abs(r))) <= 1e-14 * scale:
                return x
            h = 1e-7 * max(1.0, float(np.max(np.abs(u))))
            A = np.empty((len(D), d))
            for c in range(d):
                e = np.zeros(d)
                e[c] = h
                A[:, c] = (self.x(u + e)[D] - self.x(u - e)[D]) / (2 * h)
            du = np.linalg.lstsq(A, -r, rcond=1e-10)[0]
            if not np.all(np.isfinite(du)):
                return None
            u = u + du
        x = self.x(u)
        return x if float(np.max(np.abs(x[D] - delta))) <= 1e-9 * scale else None


# --------------------------------------------------------------------------- tracker

@dataclass
class PathTracker:
    """Step-controlled continuation along a :class:`Drive` (module docstring).

    Parameters
    ----------
    mechanism : Mechanism
        Parameters substituted.
    drive : Drive
    predictor_tol : float
        Largest accepted ``|corrected - predicted|`` relative to the step length.
    order : int
        Initial predictor order (adapted within :data:`ORDERS`).
    tol : float
        Relative rank tolerance handed to the reduction.
    """

    mechanism: Mechanism
    drive: Drive
    predictor_tol: float = 1e-3
    order: int = 4
    tol: float = 1e-9
    system: LoopClosure = field(init=False, repr=False)
    steps_taken: int = field(default=0, init=False)
    steps_rejected: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        self.system = LoopClosure.at(self.mechanism, np.zeros(self.mechanism.n))

    @property
    def passive(self) -> list[int]:
        D = set(self.drive.joints)
        return [j for j in range(self.mechanism.n) if j not in D]

    def residual(self, q: np.ndarray) -> float:
        r = self.system.residual(q)
        return float(np.max(np.abs(r))) if r.size else 0.0

    def close_at(self, q_guess: np.ndarray, dvals: np.ndarray, tol: float = _CORRECT_TOL
                 ) -> tuple[np.ndarray, bool]:
        """Correct ``q_guess`` onto ``V`` with ``q_D = dvals`` held (Gauss-Newton on the passive joints)."""
        q = np.array(q_guess, dtype=float)
        q[list(self.drive.joints)] = dvals
        P = self.passive
        bound = tol * self.system.scale
        best, since = np.inf, 0
        for _ in range(40):
            r, A = self.system.evaluate(q)
            res = float(np.max(np.abs(r))) if r.size else 0.0
            if res <= bound:
                return q, True
            if res < 0.5 * best:
                best, since = res, 0
            else:
                since += 1
                if since >= 6:
                    break
            dq = np.linalg.lstsq(A[:, P], -r, rcond=1e-13)[0]
            if not np.all(np.isfinite(dq)):
                break
            q[P] += dq
        return q, self.residual(q) <= max(bound, 1e-11 * self.system.scale)

    def predictor(self, q: np.ndarray, order: int | None = None) -> SeriesPredictor:
        return SeriesPredictor(self.mechanism, q, self.order if order is None else order,
                               self.drive.joints, self.tol)

    def point_at(self, pred: SeriesPredictor, t: float, tol: float = _CORRECT_TOL
                 ) -> tuple[np.ndarray, bool]:
        """Closed configuration at ``t`` continued from the predictor's base point (no step control)."""
        target = self.drive.at(t)
        x = pred.solve(target - pred.q[list(self.drive.joints)])
        if x is None:
            return pred.q.copy(), False
        return self.close_at(pred.q + x, target, tol)

    def advance(self, q: np.ndarray, t: float, t_b: float, h: float, prev_dir: np.ndarray | None,
                h_min: float = 1e-7) -> tuple[float, np.ndarray, float] | None:
        """One accepted step from ``(t, q)`` towards ``t_b`` (at most ``h``), with step control.

        Returns ``(t_new, q_new, h_next)`` or ``None`` when no step above ``h_min`` is acceptable
        (typically a turning point of the driven joints ahead).
        """
        h = min(h, t_b - t)
        pred = self.predictor(q)
        D = list(self.drive.joints)
        while h >= h_min:
            tn = t + h
            target = self.drive.at(tn)
            x = pred.solve(target - q[D])
            if x is not None:
                qc, ok = self.close_at(q + x, target)
                if ok:
                    step = qc - q
                    ns = float(np.linalg.norm(step))
                    err = float(np.linalg.norm(qc - (q + x)))
                    turned = (prev_dir is not None and ns > 0
                              and float(step @ prev_dir) < 0.5 * ns * float(np.linalg.norm(prev_dir)))
                    if err <= self.predictor_tol * max(ns, 1e-9) and not turned:
                        self.steps_taken += 1
                        # order adaptivity: far more accurate than needed -> cheaper order
                        if err < 1e-4 * self.predictor_tol * max(ns, 1e-9):
                            self.order = _lower(self.order)
                        return tn, qc, 2 * h
            self.steps_rejected += 1
            h /= 2
            if self.order < ORDERS[-1] and h < 0.25 * (t_b - t):
                self.order = _higher(self.order)
                pred = self.predictor(q)
        return None

    def step(self, q_a: np.ndarray, t_a: float, t_b: float, tangent: np.ndarray | None,
             h_min: float = 1e-7) -> tuple[list[tuple[float, np.ndarray]], str]:
        """Advance from ``(t_a, q_a)`` to ``t_b`` by :meth:`advance`; returns the accepted points and a status."""
        pts: list[tuple[float, np.ndarray]] = []
        t, q, h = t_a, q_a, t_b - t_a
        prev = tangent
        while t < t_b - 1e-15:
            out = self.advance(q, t, t_b, h, prev, h_min)
            if out is None:
                return pts, "step underflow"
            tn, qn, h = out
            prev = qn - q
            t, q = tn, qn
            pts.append((t, q))
        return pts, "ok"

    def approach(self, q0: np.ndarray) -> np.ndarray:
        """From a closed ``q0`` to the drive's first sample, continued along a straight drive segment."""
        start = q0[list(self.drive.joints)]
        goal = self.drive.values[0]
        if np.allclose(start, goal, atol=1e-14):
            return self.close_at(q0, goal)[0]
        seg = Drive(self.drive.names, self.drive.joints, np.vstack([start, goal]))
        sub = PathTracker(self.mechanism, seg, self.predictor_tol, self.order, self.tol)
        pts, status = sub.step(q0, 0.0, 1.0, None)
        if status != "ok":
            raise UnsupportedError(
                f"cannot continue from the start configuration to the first sample of the path "
                f"({status} at t = {pts[-1][0] if pts else 0.0:.6g} of the approach)")
        return pts[-1][1]


def _lower(order: int) -> int:
    return ORDERS[max(ORDERS.index(order) - 1, 0)] if order in ORDERS else 4


def _higher(order: int) -> int:
    return ORDERS[min(ORDERS.index(order) + 1, len(ORDERS) - 1)] if order in ORDERS else 4


def naive_newton_path(mechanism: Mechanism, drive: Drive, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Baseline: Newton on the passive joints from the previous sample, no predictor, no step control.

    Returns ``(Q, ok)``: configurations ``(N, n)`` and per-sample convergence flags.
    """
    tracker = PathTracker(mechanism, drive)
    Q = np.zeros((drive.samples, mechanism.n))
    ok = np.zeros(drive.samples, dtype=bool)
    q = np.array(q0, dtype=float)
    for i in range(drive.samples):
        q, ok[i] = tracker.close_at(q, drive.values[i], tol=1e-12)
        Q[i] = q
    return Q, ok
