"""The body graph of a mechanism: tree paths, world screws and body twists at a configuration.

Bodies are the vertices of the topological graph, joints its edges (``Joint.bodies = (A, B)``: the
screw moves B relative to A).  A spanning tree is grown breadth-first from the ground body ("ground"
if present, else the first body named; for robots read by Pinocchio: the root link), as in
:func:`pinlocal.mechanism.fundamental_cycles`.  The motion of body ``b`` relative to its reference
placement is the product of exponentials along its tree path,
``P_b(q) = prod_k exp(s_k q_k hat(Y_k))`` (``s_k = +1`` when the path crosses joint ``k`` from its
A to its B), so that

* the world screw of joint ``j`` at ``q`` is ``S_j(q) = Ad_{P_A(q)} Y_j`` (seed eq. Si, spatial);
* the twist of body ``b`` (omega first, world frame, README: omega-first convention) is ``V_b = sum_{k in path(b)} s_k S_k(q) dq_k``.

Mimic joints (``x_m = a x_j + b``) are edges of the graph too: a path crossing one has the factor
``exp(s a x_j hat(Y_m))`` there (chain rule), so its screw enters the twist in the column of its leader
``j`` with factor ``a``; a body behind a mimic joint (a gripper's coupled finger) is an output like any.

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

from .errors import ModelError, UnsupportedError
from .mechanism import Loop, Mechanism
from .screws import Ad, exp_screw

__all__ = ["has_bodies", "ground_body", "body_names", "body_paths", "body_motion", "world_screws_by_bodies",
           "mimic_world_screws", "body_twist_jacobian", "rebased"]


def has_bodies(mech: Mechanism) -> bool:
    """Every joint, and every mimic joint, names the two bodies it connects."""
    return mech.n > 0 and all(j.bodies is not None for j in (*mech.joints, *mech.mimics))


def body_names(mech: Mechanism) -> list[str]:
    """Bodies in order of first appearance, joints before mimic joints (``[]`` without a body graph)."""
    out: list[str] = []
    for j in (*mech.joints, *mech.mimics):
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


def body_paths(mech: Mechanism) -> dict[str, Loop]:
    """Tree path of every body from the ground, as an open chain: ``{body: Loop}`` in order from the ground.

    The edges of the body graph are the joints and the mimic joints.  Each path is a :class:`Loop`
    named after the body (no closure): ``joints[k]`` the variable of position ``k``, ``signs[k] = +1``
    when the path crosses the joint from its body A to its body B, ``mimic[k]`` the index of the
    mimic joint crossed there (``-1``: the joint ``joints[k]`` itself; ``mimic`` is empty when the
    path crosses no mimic joint).  A mimic position's factor is ``exp(s a x_leader hat(Y_m))``
    (chain rule), read by :meth:`Mechanism.chain_reference_screws`.

    Examples
    --------
    >>> import pinlocal
    >>> p = body_paths(pinlocal.load(pinlocal.model_path("five_bar")))
    >>> (p["link2"].joints, p["link2"].signs), (p["link3"].joints, p["link3"].signs)
    (((0, 1), (1, 1)), ((4, 3), (1, -1)))
    """
    if not has_bodies(mech):
        raise ModelError(f"{mech.source or mech.name}: joint bodies are needed "
                         "(give `bodies` for every joint and mimic joint)")
    root = ground_body(mech)
    # edge e: (variable, mimic index or -1, bodies); joints first, so models without mimics keep their tree
    edges = [(j, -1, jt.bodies) for j, jt in enumerate(mech.joints)]
    edges += [(mi.leader, k, mi.bodies) for k, mi in enumerate(mech.mimics)]
    adj: dict[str, list[tuple[int, str, int]]] = {}
    for e, (_, _, (a, b)) in enumerate(edges):
        adj.setdefault(a, []).append((e, b, 1))
        adj.setdefault(b, []).append((e, a, -1))
    tree: dict[str, tuple[tuple[int, int], ...]] = {root: ()}
    queue = deque([root])
    while queue:
        u = queue.popleft()
        for e, v, s in sorted(adj[u]):
            if v not in tree:
                tree[v] = tree[u] + ((e, s),)
                queue.append(v)
    paths = {}
    for body, steps in tree.items():
        mim = tuple(edges[e][1] for e, _ in steps)
        paths[body] = Loop(body, tuple(edges[e][0] for e, _ in steps), tuple(s for _, s in steps), None,
                           mim if any(k >= 0 for k in mim) else ())
    return paths


def _path_screws(m: Mechanism, path: Loop) -> np.ndarray:
    """Signed position screws of ``path`` as floats, ``s Y_j`` or ``s a Y_m``; shape ``(len, 6)``.

    A path through mimic joints is read through :meth:`Mechanism.chain_reference_screws`, the one
    place that applies the multiplier; other paths from the cached float screws.
    """
    if not path.mimic:
        return np.asarray(path.signs, dtype=float)[:, None] * m.screw_array()[list(path.joints)].reshape(-1, 6)
    return np.array([[float(e) for e in z] for z in m.chain_reference_screws(path)], dtype=float).reshape(-1, 6)


def _motion(Z: np.ndarray, q: np.ndarray, path: Loop) -> np.ndarray:
    """``prod_k exp(q_{v_k} hat(Z_k))`` along ``path`` (its position screws ``Z``)."""
    g = np.eye(4)
    for z, j in zip(Z, path.joints):
        g = g @ exp_screw(z, q[j])
    return g


def body_motion(mech: Mechanism, body: str, q: Sequence[float] | None = None) -> np.ndarray:
    """``P_b(q)``: the motion (4x4) of body ``body`` from its reference placement, along its tree path."""
    m = mech.substituted() if mech.parameters else mech
    path = _body_path(m, body)
    return _motion(_path_screws(m, path), m.configuration(q), path)


def _body_path(m: Mechanism, body: str) -> Loop:
    paths = body_paths(m)
    if body not in paths:
        raise ModelError(f"{m.source or m.name}: output '{body}' is not a body of the model "
                         f"(bodies: {', '.join(paths)})")
    return paths[body]


def _world_screws(mech: Mechanism, q: Sequence[float] | None, mimic: bool) -> np.ndarray:
    """``Ad_{P_A(q)} Y`` for every joint (``mimic`` False) or every mimic joint (True); shape ``(count, 6)``."""
    m = mech.substituted() if mech.parameters else mech
    qv = m.configuration(q)
    paths = body_paths(m)
    items = m.mimics if mimic else m.joints
    Y = np.array([[float(e) for e in mi.screw] for mi in items], dtype=float).reshape(-1, 6) if mimic \
        else m.screw_array()
    out = np.empty((len(items), 6))
    for j, jt in enumerate(items):
        path = paths[jt.bodies[0]]
        out[j] = Ad(_motion(_path_screws(m, path), qv, path)) @ Y[j]
    return out


def world_screws_by_bodies(mech: Mechanism, q: Sequence[float] | None = None) -> np.ndarray:
    """``S_j(q) = Ad_{P_A(q)} Y_j`` for every joint (A: the body joint ``j`` moves relative to); shape ``(n, 6)``."""
    return _world_screws(mech, q, mimic=False)


def mimic_world_screws(mech: Mechanism, q: Sequence[float] | None = None) -> np.ndarray:
    """``S_m(q) = Ad_{P_A(q)} Y_m`` for every mimic joint (its own screw, without the multiplier); shape ``(k, 6)``."""
    return _world_screws(mech, q, mimic=True)


def body_twist_jacobian(mech: Mechanism, body: str, q: Sequence[float] | None = None) -> np.ndarray:
    """Map ``dq -> V_body`` (omega first, world frame); shape ``(6, n)``.

    Column ``v`` sums ``Ad_{G_k} Z_k`` over the positions ``k`` of the body's tree path whose variable
    is ``v`` (``Z_k = s_k Y_j``, or ``s_k a Y_m`` for a mimic joint: the chain rule; ``G_k`` the
    product of the factors before ``k``).

    Examples
    --------
    >>> import pinlocal
    >>> m = pinlocal.load(pinlocal.model_path("five_bar"))
    >>> body_twist_jacobian(m, "link2")[[2, 3, 4], :2].tolist()     # w_z, v_x, v_y of joints 1, 2
    [[1.0, 1.0], [0.0, 2.0], [0.0, -1.0]]
    """
    m = mech.substituted() if mech.parameters else mech
    path = _body_path(m, body)
    Z = _path_screws(m, path)
    qv = m.configuration(q)
    out = np.zeros((6, m.n))
    g = np.eye(4)
    for z, j in zip(Z, path.joints):
        out[:, j] += Ad(g) @ z
        g = g @ exp_screw(z, qv[j])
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
    import sympy as sp
    m = mech.substituted() if mech.parameters else mech
    qv = m.configuration(q)
    if not np.any(qv) and all(lp.closure is None for lp in m.loops):
        return replace(m, q0=None)
    m.require_closed(qv)
    if has_bodies(m):
        S, SM = world_screws_by_bodies(m, qv), mimic_world_screws(m, qv)
    else:
        S, SM = _loop_world_screws(m, qv), _mimics_at(m, qv)
    scale = max(1.0, float(np.max(np.abs(S))))

    def floats(y):
        return tuple(sp.Integer(0) if abs(v) < 1e-15 * scale else sp.Float(float(v), 17) for v in y)

    joints = tuple(replace(j, screw=floats(S[i])) for i, j in enumerate(m.joints))
    mimics = tuple(mi if SM[k] is None else replace(mi, screw=floats(SM[k])) for k, mi in enumerate(m.mimics))
    loops = tuple(Loop(lp.name, lp.joints, lp.signs, None, lp.mimic) for lp in m.loops)
    return replace(m, joints=joints, mimics=mimics, loops=loops, q0=None, robot=None)


def _mimics_at(m: Mechanism, q: np.ndarray) -> list:
    """Without a body graph: mimic screws ``S_m(q)`` read off a loop position that carries them (None if none).

    Position ``k`` of loop ``l`` has the instantaneous screw ``s_k a S_m(q)``
    (:meth:`Mechanism.loop_screws`); mimics in no loop do not matter near ``q``
    and keep their reference screws.
    """
    out: list = [None] * len(m.mimics)
    for l, lp in enumerate(m.loops):
        if not lp.mimic:
            continue
        S = m.loop_screws(l, q)
        for k, mi in enumerate(lp.mimic):
            if mi >= 0:
                out[mi] = S[k] / (lp.signs[k] * float(m.mimics[mi].multiplier))
    return out
