"""Joint position limits of robots (URDF ``<limit lower= upper=>``, MJCF ``range``).

The loaders keep the limits on the mechanism (:attr:`Mechanism.limits`, one
``(lower, upper)`` or ``None`` per joint; :attr:`Mimic.limits` for coupled
joints), in the loader's joint values: Pinocchio's configuration of 1-DOF
joints.  The analysis is local and ignores them, but says when the
configuration or a candidate motion leaves them (:func:`limit_notes`),
assembly keeps inside them (:func:`bounds_for`) and ``scan`` stops where a
path reaches one (:func:`limit_crossing`, event kind ``limit``).

Spherical revolute triples re-based by :func:`pinlocal.assembly.rebase_triple`
have variables in another chart; their values are mapped back with
``robot.original_configuration`` before comparing, and they get no solver
bounds.  A mimic joint's value is ``a x_leader + offset``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .mechanism import Mechanism

__all__ = ["LimitHit", "joint_values", "violations", "bounds_for", "limit_crossing", "limit_margin", "limit_notes"]


@dataclass(frozen=True)
class LimitHit:
    """A joint at or beyond one of its limits.

    Attributes
    ----------
    joint : str
    value : float
        Its value (loader's joint value; for a mimic joint ``a x_leader + offset``).
    lower, upper : float
    side : {"lower", "upper"}
        Which limit is reached or crossed.
    """

    joint: str
    value: float
    lower: float
    upper: float
    side: str

    def text(self) -> str:
        return (f"joint '{self.joint}' = {self.value:.6g} is at or beyond its {self.side} limit "
                f"(limits [{self.lower:.6g}, {self.upper:.6g}])")


def _charted(mech: Mechanism) -> set[int]:
    charts = getattr(mech.robot, "charts", None) or {}
    return {i for g in charts for i in g}


def joint_values(mech: Mechanism, q: Sequence[float] | None = None) -> np.ndarray:
    """Joint values of ``q`` (default ``q0``) in the loader's charts (re-based triples mapped back); shape ``(n,)``."""
    q = mech.configuration(q)
    robot = mech.robot
    if getattr(robot, "charts", None):
        return np.asarray(robot.original_configuration(q), dtype=float)
    return q.copy()


def _entries(mech: Mechanism, values: np.ndarray) -> list[tuple[str, float, tuple[float, float]]]:
    out = []
    for i, lim in enumerate(mech.limits):
        if lim is not None:
            out.append((mech.joints[i].name, float(values[i]), lim))
    for m in mech.mimics:
        if getattr(m, "limits", None) is not None:
            out.append((m.name, float(m.multiplier) * float(values[m.leader]) + float(m.offset), m.limits))
    return out


def violations(mech: Mechanism, q: Sequence[float] | None = None, tol: float = 1e-9) -> list[LimitHit]:
    """Joints of ``q`` (default ``q0``) at or beyond a limit (within ``tol`` relative to the range, at least ``tol``)."""
    if not mech.limits and not mech.mimics:
        return []
    out = []
    for name, v, (lo, hi) in _entries(mech, joint_values(mech, q)):
        eps = tol * max(1.0, hi - lo)
        if v <= lo + eps:
            out.append(LimitHit(name, v, lo, hi, "lower"))
        elif v >= hi - eps:
            out.append(LimitHit(name, v, lo, hi, "upper"))
    return out


def bounds_for(mech: Mechanism, q: Sequence[float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Solver bounds ``(lo, hi)`` on the joint variables (shape ``(n,)`` each; infinite where none).

    Mimic limits bound their leader (``a x + b`` in range).  Joints of
    re-based triples get none.  A bound that ``q`` already violates is dropped
    (assembly must be able to start there).
    """
    n = mech.n
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    skip = _charted(mech)
    for i, lim in enumerate(mech.limits):
        if lim is not None and i not in skip:
            lo[i], hi[i] = max(lo[i], lim[0]), min(hi[i], lim[1])
    for m in mech.mimics:
        lim = getattr(m, "limits", None)
        a = float(m.multiplier)
        if lim is None or a == 0 or m.leader in skip:
            continue
        b = float(m.offset)
        l2, h2 = sorted(((lim[0] - b) / a, (lim[1] - b) / a))
        lo[m.leader], hi[m.leader] = max(lo[m.leader], l2), min(hi[m.leader], h2)
    x = mech.configuration(q)
    bad = (x < lo) | (x > hi) | (lo >= hi)
    lo[bad], hi[bad] = -np.inf, np.inf
    return lo, hi


def limit_crossing(mech: Mechanism, q_a: Sequence[float], q_b: Sequence[float]
                   ) -> tuple[float, LimitHit] | None:
    """First limit reached on the segment from ``q_a`` to ``q_b`` (joint values interpolated linearly).

    Returns ``(t, hit)`` with ``t`` in ``[0, 1]`` the fraction of the segment,
    or ``None``.  ``scan`` calls it between consecutive path samples and
    reports an event of kind ``limit`` at ``t`` (then refines on the true
    path if it wishes: ``violations`` decides at a point).
    """
    va, vb = joint_values(mech, q_a), joint_values(mech, q_b)
    best = None
    for (name, a, (lo, hi)), (_, b, _) in zip(_entries(mech, va), _entries(mech, vb)):
        for bound, side in ((lo, "lower"), (hi, "upper")):
            inside_a = a > lo if side == "lower" else a < hi
            inside_b = b > lo if side == "lower" else b < hi
            if inside_a and not inside_b:
                t = (bound - a) / (b - a) if b != a else 0.0
                if best is None or t < best[0]:
                    best = (float(min(1.0, max(0.0, t))), LimitHit(name, bound, lo, hi, side))
    return best


def limit_margin(mech: Mechanism, q: Sequence[float], hit: LimitHit) -> float:
    """Signed distance of joint ``hit.joint`` at ``q`` from its ``hit.side`` limit: positive inside the range.

    A smooth function of ``q`` (the loader's joint value is affine in the variables, or the chart map):
    ``scan`` locates the limit on the path as its zero.
    """
    for name, v, (lo, hi) in _entries(mech, joint_values(mech, q)):
        if name == hit.joint:
            return v - lo if hit.side == "lower" else hi - v
    raise KeyError(hit.joint)


def limit_notes(mech: Mechanism, q: Sequence[float] | None = None,
                motions: Sequence[Sequence[float]] = (), tol: float = 1e-9) -> list[str]:
    """Notes for ``analyze``: the configuration outside (or on) a limit, and motions that leave one at once.

    ``motions`` are unit tangent directions in the joint variables (e.g. the
    branches' tangents); a motion leaves a limit when the joint sits on it
    and the direction points out of the range.
    """
    notes = []
    hits = violations(mech, q, tol)
    for h in hits:
        beyond = (h.side == "lower" and h.value < h.lower) or (h.side == "upper" and h.value > h.upper)
        notes.append(("the configuration is outside the joint limits: " if beyond else
                      "the configuration is on a joint limit: ") + h.text())
    if not hits or not motions:
        return notes
    names = mech.joint_names
    for k, d in enumerate(motions):
        d = np.asarray(d, dtype=float)
        for h in hits:
            if h.joint in names:
                rate = d[names.index(h.joint)]
            else:
                m = next(m for m in mech.mimics if m.name == h.joint)
                rate = float(m.multiplier) * d[m.leader]
            out = rate < -1e-9 if h.side == "lower" else rate > 1e-9
            if out:
                notes.append(f"candidate motion {k + 1} leaves the joint limits at once "
                             f"(joint '{h.joint}' moves past its {h.side} limit)")
    return notes
