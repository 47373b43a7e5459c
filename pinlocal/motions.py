"""Candidate motions leaving a configuration along the true c-space (above the analysis).

:func:`candidate_motions` turns the local analysis (:func:`pinlocal.analysis.analyze`: real
half-branches with their parametrisations) into traced motions on the TRUE loops
(:mod:`pinlocal.continuation`), or finds the half-branches numerically when the analysis does not
apply.  The visualisers receive a :class:`MotionSet`; they never run the analysis themselves.

The continuation names of the first release (``LoopClosure``, ``correct``, ``trace``, ...) are
re-exported from :mod:`pinlocal.continuation`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .analysis import Analysis, analyze
from .continuation import (DEFAULT_TOL, LoopClosure, Predictor, Trace, TruncatedSystem, correct,
                           half_branch_starts, kernel_basis, trace, trace_branch, trace_truncated)
from .errors import UnsupportedError
from .mechanism import Mechanism
from .progress import progress
from .tolerances import DEFAULT_TOLERANCES

__all__ = ["Motion", "MotionSet", "candidate_motions", "LoopClosure", "TruncatedSystem", "Trace", "correct",
           "trace", "trace_branch", "trace_truncated", "half_branch_starts", "kernel_basis", "DEFAULT_TOL"]


# --------------------------------------------------------------------------
# candidate motions
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Motion:
    """One candidate motion leaving ``q0`` along the true c-space.

    Attributes
    ----------
    label : str
        E.g. ``"branch 1"`` or ``"+ker 2"``.
    tangent : ndarray (n,)
        Unit tangent ray (from the analysis, or the kernel direction, or a secant estimate).
    smooth : bool or None
        Whether the branch is a smooth curve through ``q0`` (``None``: unknown).
    source : str
        ``"analysis"`` (a branch of :func:`pinlocal.analysis.analyze`), ``"kernel"``
        (regular point: a direction of a basis of ker J) or ``"numerical"``
        (a half-branch found by :func:`half_branch_starts`).
    q : ndarray (k + 1, n)
        Configurations; row 0 is ``q0``.
    residuals : ndarray (k + 1,)
        Closure residual of each row (max entry of ``f_l - I``).
    complete : bool
    """

    label: str
    tangent: np.ndarray
    smooth: bool | None
    source: str
    q: np.ndarray
    residuals: np.ndarray
    complete: bool

    def moving_joints(self, rtol: float = 1e-3) -> list[int]:
        """Joints whose variable changes along the motion (relative to the largest change)."""
        dq = np.max(np.abs(self.q - self.q[0]), axis=0)
        top = float(np.max(dq)) if dq.size else 0.0
        return [j for j in range(dq.size) if top > 0 and dq[j] > rtol * top]


@dataclass(frozen=True)
class MotionSet:
    """Candidate motions at a configuration, with the facts they rest on."""

    q0: np.ndarray
    rank: int
    kernel: np.ndarray                  # (n, d) basis of ker J(q0)
    motions: list[Motion] = field(default_factory=list)
    type: str | None = None             # from the analysis when available
    local_dof: int | None = None
    note: str = ""
    analysis: Analysis | None = field(default=None, repr=False)   # the analysis the motions rest on


def _analysis(mechanism: Mechanism, q, order, tol) -> tuple[Analysis | None, str]:
    """The local analysis, or None (with the reason) when it does not support the case."""
    try:
        return analyze(mechanism, q=q, order=order, tol=tol), ""
    except UnsupportedError as exc:
        return None, f"local analysis unsupported here ({exc}): numerical half-branches"


def _tangent_estimates(system, pts: np.ndarray, fine: float = 1e-4) -> np.ndarray:
    """Unit tangent rays of numerical half-branches: the secant at a much smaller radius.

    The secant at radius ``rho`` deviates from the tangent ray by ``O(rho)`` on a
    smooth branch and by ``O(rho^(1/2))`` at an ordinary cusp, so the points on
    the sphere of radius ``fine`` (corrected to 1e-14) are matched to ``pts``
    by direction.  If their number differs, the secants of ``pts`` are returned.
    """
    units = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    small = half_branch_starts(system, fine, tol=1e-14, max_points=len(pts))
    if len(small) != len(pts):
        return units
    su = small / np.linalg.norm(small, axis=1, keepdims=True)
    match = np.argmax(units @ su.T, axis=1)
    if len(set(match.tolist())) != len(pts):
        return units
    return su[match]


def candidate_motions(mechanism: Mechanism, q: Sequence[float] | None = None, *, order: int | None = None,
                      tol: float | None = None, steps: int = 30, step_size: float = 0.025,
                      radius: float | None = None, use_analysis: bool = True,
                      analysis: Analysis | None = None) -> MotionSet:
    """Animatable candidate motions leaving ``q`` along the true c-space.

    * With the local analysis (:func:`pinlocal.analysis.analyze`): one motion per real
      half-branch (predictor ``Branch.predict``); at a regular point (type
      ``"regular"``) each direction of a basis of ``ker J``, both signs.
    * Without it: the half-branches found numerically by :func:`half_branch_starts`
      when they are finitely many (a curve germ), else (a germ of dimension
      ``> 1``) the kernel basis directions, both signs.

    Every motion is corrected onto ``f_l = I`` (:func:`trace`); its residuals are kept.
    An ``analysis`` already computed at ``q`` is used instead of running :func:`~pinlocal.analysis.analyze`.
    """
    system = LoopClosure.at(mechanism, q)
    system.mechanism.require_closed(system.q0)
    J = system.mechanism.jacobian(system.q0)
    rtol = tol if tol is not None else DEFAULT_TOLERANCES.rank
    N = kernel_basis(J, rtol)
    rank = system.n - N.shape[1]
    starts: list[tuple[str, np.ndarray, bool | None, str, Predictor | np.ndarray]] = []
    if analysis is not None:
        result, note = analysis, ""
    elif use_analysis:
        result, note = _analysis(mechanism, q, order, tol)
    else:
        result, note = None, "numerical half-branches"
    typ = getattr(result, "type", None)
    local_dof = getattr(result, "local_dof", None)
    if result is not None and getattr(result, "branches", None):
        for i, b in enumerate(result.branches):
            t = np.asarray(b.tangent, dtype=float)
            starts.append((f"branch {i + 1}", t, bool(b.smooth), "analysis", b.predict))
    elif result is not None and typ == "isolated":
        pass
    elif result is not None and typ == "regular":
        for k in range(N.shape[1]):
            for sgn, name in ((1, "+"), (-1, "-")):
                starts.append((f"{name}ker {k + 1}", sgn * N[:, k], True, "kernel", sgn * N[:, k]))
    elif N.shape[1]:
        rho = radius if radius is not None else step_size
        pts = half_branch_starts(system, rho, max_points=16)
        if 0 < len(pts) <= 16:
            units = _tangent_estimates(system, pts)
            for i, p in enumerate(pts):
                # smooth through q0 if some other half-branch leaves in the opposite direction
                smooth = bool(np.any(units @ units[i] < -0.999))
                starts.append((f"branch {i + 1}", units[i], smooth, "numerical",
                               (lambda s, p=p: p * (s / rho))))
        else:
            for k in range(N.shape[1]):
                for sgn, name in ((1, "+"), (-1, "-")):
                    starts.append((f"{name}ker {k + 1}", sgn * N[:, k], None, "kernel", sgn * N[:, k]))
            note = note or "germ of dimension > 1: kernel directions"
    motions = []
    for label, t, smooth, source, pred in progress(starts, desc="tracing motions"):
        tr = trace(system, pred, steps=steps, step_size=step_size)
        Q = system.q0[None, :] + tr.x
        res = np.array([system.mechanism.closure_residual(qq) for qq in Q])
        motions.append(Motion(label, t / max(np.linalg.norm(t), 1e-300), smooth, source, Q, res, tr.complete))
    return MotionSet(system.q0, rank, N, motions, typ, local_dof, note, result)
