"""The body graph of a mechanism: tree paths, world screws and body twists at a configuration.

Bodies are the vertices of the topological graph, joints its edges (``Joint.bodies = (A, B)``: the
screw moves B relative to A).  A spanning tree is grown breadth-first from the ground body ("ground"
if present, else the first body named; for robots read by Pinocchio: the root link), as in
:func:`pinlocal.mechanism.fundamental_cycles`.  The motion of body ``b`` relative to its reference
placement is the product of exponentials along its tree path,
``P_b(q) = prod_k exp(s_k q_k hat(Y_k))`` (``s_k = +1`` when the path crosses joint ``k`` from its
A to its B), so that

* the world screw of joint ``j`` at ``q`` is ``S_j(q) = Ad_{P_A(q)} Y_j`` (seed eq. Si, spatial);
* the twist of body ``b`` (omega first, world frame, SPEC 2) is ``V_b = sum_{k in path(b)} s_k S_k(q) dq_k``.

On a closed configuration every path to a body gives the same motion, so the choice of tree is
immaterial there.  For robots read through Pinocchio the joints' bodies form the kinematic tree
itself, so these are Pinocchio's world Jacobian columns (tested against
``pin.getFrameJacobian(..., WORLD)``).

:func:`rebased` re-expresses a mechanism at a closed configuration ``q`` as a mechanism whose
reference configuration IS ``q`` (screws ``S_j(q)``, loops unchanged, no closure offsets):
``f_l(q + x) = I`` iff ``prod_j exp(s_j x_j hat(S_j(q))) = I`` (each loop's product is the original one
conjugated by a constant), so the two have the same configuration space near ``q``.  Locking a
joint of the re-based mechanism is then exactly deleting its factor (``exp(0) = I``).
"""
from __future__ import annotations

from collections import deque
from dataclasses import replace
from typing import Sequence

import numpy as np
import sympy as sp

from .errors import ModelError, UnsupportedError
from .mechanism import Loop, Mechanism
from .screws import Ad, exp_screw

__all__ = ["has_bodies", "ground_body", "body_names", "body_paths", "world_screws_by_bodies",
           "body_twist_jacobian", "rebased"]


def has_bodies(mech: Mechanism) -> bool:
    """Every joint names the two bodies it connects."""
    return mech.n > 0 and all(j.bodies is not None for j in mech.joints)


def body_names(mech: Mechanism) -> list[str]:
    """Bodies in order of first appearance (``[]`` without a body graph)."""
    out: list[str] = []
    for j in mech.joints:
        for b in j.bodies or ():
            if b not in out:
                out.append(b)
    return out


def ground_body(mech: Mechanism) -> str:
    """"ground" if a joint names it, else the first body named (the root link of a robot)."""
    names = body_names(mech)
    if not names:
        raise ModelError(f"{mech.source or mech.name}: the joints name no bodies")
    return "ground" if "ground" in names else names[0]


def body_paths(mech: Mechanism) -> dict[str, tuple[tuple[int, ...], tuple[int, ...]]]:
    """Tree path of every body from the ground: ``{body: (joints, signs)}`` in order from the ground.

    Examples
    --------
    >>> import pinlocal
    >>> p = body_paths(pinlocal.load(pinlocal.model_path("five_bar")))
    >>> p["link2"], p["link3"]
    (((0, 1), (1, 1)), ((4, 3), (1, -1)))
    """
    if not has_bodies(mech):
        raise ModelError(f"{mech.source or mech.name}: joint bodies are needed (give `bodies` for every joint)")
    root = ground_body(mech)
    adj: dict[str, list[tuple[int, str, int]]] = {}
    for j, jt in enumerate(mech.joints):
        a, b = jt.bodies
        adj.setdefault(a, []).append((j, b, 1))
        adj.setdefault(b, []).append((j, a, -1))
    paths: dict[str, tuple[tuple[int, ...], tuple[int, ...]]] = {root: ((), ())}
    queue = deque([root])
    while queue:
        u = queue.popleft()
        for j, v, s in sorted(adj[u]):
            if v not in paths:
                js, ss = paths[u]
                paths[v] = (js + (j,), ss + (s,))
                queue.append(v)
    return paths


def _motion(Y: np.ndarray, q: np.ndarray, joints: Sequence[int], signs: Sequence[int]) -> np.ndarray:
    g = np.eye(4)
    for j, s in zip(joints, signs):
        g = g @ exp_screw(s * Y[j], q[j])
    return g


def world_screws_by_bodies(mech: Mechanism, q: Sequence[float] | None = None) -> np.ndarray:
    """``S_j(q) = Ad_{P_A(q)} Y_j`` for every joint (A: the body joint ``j`` moves relative to); shape ``(n, 6)``."""
    m = mech.substituted() if mech.parameters else mech
    Y = m.screw_array()
    qv = m.configuration(q)
    paths = body_paths(m)
    out = np.empty((m.n, 6))
    for j, jt in enumerate(m.joints):
        js, ss = paths[jt.bodies[0]]
        out[j] = Ad(_motion(Y, qv, js, ss)) @ Y[j]
    return out


def body_twist_jacobian(mech: Mechanism, body: str, q: Sequence[float] | None = None) -> np.ndarray:
    """Map ``dq -> V_body`` (omega first, world frame); shape ``(6, n)``.

    Column ``k`` is ``s_k S_k(q)`` for the joints on the body's tree path, zero elsewhere.

    Examples
    --------
    >>> import pinlocal
    >>> m = pinlocal.load(pinlocal.model_path("five_bar"))
    >>> body_twist_jacobian(m, "link2")[[2, 3, 4], :2].tolist()     # w_z, v_x, v_y of joints 1, 2
    [[1.0, 1.0], [0.0, 2.0], [0.0, -1.0]]
    """
    m = mech.substituted() if mech.parameters else mech
    paths = body_paths(m)
    if body not in paths:
        raise ModelError(f"{m.source or m.name}: output '{body}' is not a body of the model "
                         f"(bodies: {', '.join(paths)})")
    Y = m.screw_array()
    qv = m.configuration(q)
    js, ss = paths[body]
    out = np.zeros((6, m.n))
    g = np.eye(4)
    for j, s in zip(js, ss):
        out[:, j] += s * (Ad(g) @ Y[j])
        g = g @ exp_screw(s * Y[j], qv[j])
    return out


def _loop_world_screws(mech: Mechanism, q: np.ndarray) -> np.ndarray:
    """World screws from the loops' own prefixes; refuses when loops disagree (no body graph to decide)."""
    out = np.full((mech.n, 6), np.nan)
    scale = max(1.0, float(np.max(np.abs(mech.screw_array()))))
    for l, loop in enumerate(mech.loops):
        S = mech.loop_screws(l, q)
        for k, (j, s) in enumerate(zip(loop.joints, loop.signs)):
            y = s * S[k]
            if np.all(np.isnan(out[j])):
                out[j] = y
            elif np.max(np.abs(out[j] - y)) > 1e-9 * scale:
                raise UnsupportedError(
                    f"{mech.source or mech.name}: joint '{mech.joints[j].name}' has different screws in "
                    "different loops at this configuration; give `bodies` for every joint to re-base the model")
    return out


def rebased(mech: Mechanism, q: Sequence[float] | None = None) -> Mechanism:
    """The mechanism with reference configuration ``q`` (module docstring); ``mech`` itself when ``q`` is the reference.

    Screws become floats ``S_j(q)`` (body graph, or the loops' prefixes when all loops agree), loops
    keep their joints and signs and lose their closure offsets, ``q0`` is ``None``, the Pinocchio
    side (``robot``) is dropped: the result is a pure screw model of the same linkage near ``q``.
    """
    m = mech.substituted() if mech.parameters else mech
    qv = m.configuration(q)
    if not np.any(qv) and all(lp.closure is None for lp in m.loops):
        return replace(m, q0=None)
    m.require_closed(qv)
    S = world_screws_by_bodies(m, qv) if has_bodies(m) else _loop_world_screws(m, qv)
    scale = max(1.0, float(np.max(np.abs(S))))
    joints = tuple(replace(j, screw=tuple(sp.Integer(0) if abs(v) < 1e-15 * scale else sp.Float(float(v), 17)
                                          for v in S[i]))
                   for i, j in enumerate(m.joints))
    loops = tuple(Loop(lp.name, lp.joints, lp.signs, None, lp.mimic) for lp in m.loops)
    return replace(m, joints=joints, mimics=_mimics_at(m, qv, scale), loops=loops, q0=None, robot=None)


def _mimics_at(m: Mechanism, q: np.ndarray, scale: float) -> tuple:
    """Mimic joints with their screws ``S_m(q)``, read off a loop position that carries them.

    Position ``k`` of loop ``l`` has the instantaneous screw ``s_k a S_m(q)``
    (:meth:`Mechanism.loop_screws`); mimics in no loop do not matter near ``q``
    and keep their reference screws.
    """
    out = list(m.mimics)
    for l, lp in enumerate(m.loops):
        if not lp.mimic:
            continue
        S = m.loop_screws(l, q)
        for k, mi in enumerate(lp.mimic):
            if mi >= 0:
                y = S[k] / (lp.signs[k] * float(m.mimics[mi].multiplier))
                out[mi] = replace(out[mi], screw=tuple(sp.Integer(0) if abs(v) < 1e-15 * scale
                                                       else sp.Float(float(v), 17) for v in y))
    return tuple(out)
