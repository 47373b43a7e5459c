"""Generated geometry of a screw model: bodies, joint anchors, body placements.

A screw model lists joints and loops, not bodies.  The bodies are recovered
combinatorially:

* when every joint names its ``bodies = (A, B)`` these are used;
* otherwise, in loop ``l`` the body between loop positions ``k`` and ``k+1``
  is a *loop body* ``(l, k)`` (positions ``0`` and ``m`` are the ground).
  Every joint connects exactly two bodies, so all loop bodies on the A side
  of the occurrences of one joint are the same body (and likewise on the B
  side); a union-find over these identifications, plus "every loop starts and
  ends on the ground", gives the bodies.

Placements (README: omega-first convention, seed eq. f): with reference screws ``Y_j`` in the world
frame at ``q = 0``, a body reached from the ground along a path of joints
has placement ``g(q) = prod exp(+-q_j hat(Y_j))`` along the path (``+`` when
the path passes the joint from A to B), so every body is drawn at
``g(q) p`` for its points ``p`` at the reference configuration.  On V any
path gives the same placement (``f_l = I``); a breadth-first spanning tree
from the ground is used.

Joint anchors (where a joint is drawn) are points of its axis: for a revolute
or helical joint the point of its axis closest to the axes of the other
joints of its two bodies (their common point for concurrent axes, as in
spherical and universal joints), ties broken towards the centroid of those
joints; for a prismatic joint (a direction only) the centroid of its
neighbours' anchors.
"""
from __future__ import annotations

import sys
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..mechanism import Mechanism
from ..screws import exp_screw

__all__ = ["Body", "LinkageGeometry", "linkage_geometry", "body_placements", "joint_lines", "joint_points", "drawn_points",
           "bar_radius", "view_direction", "robot_visuals"]


@dataclass(frozen=True)
class Body:
    """A rigid body: its name, the joints attached to it, whether it is the ground."""

    name: str
    joints: tuple[int, ...]
    ground: bool = False


@dataclass(frozen=True)
class LinkageGeometry:
    """What is needed to draw a screw model.

    Attributes
    ----------
    bodies : tuple of Body
    joint_bodies : tuple of (int, int)
        ``(A, B)`` body indices per drawn joint (the joint moves B relative to A).  The drawn
        joints are the mechanism's ``n`` joints, then its mimic joints (index ``n + k``), here
        and in ``tree``, ``anchors``, ``axes`` and ``Body.joints``.
    ground : int
        Index of the ground body.
    tree : tuple of (int, int, int, int)
        ``(body, parent, joint, sign)`` in breadth-first order from the ground:
        ``g_body = g_parent exp(sign q_joint hat(Y_joint))``.
    anchors : ndarray (n + k, 3)
        Reference position of each joint (a point of its axis).
    axes : ndarray (n + k, 3)
        Unit axis (revolute, helical) or direction (prismatic) of each joint.
    scale : float
        Size of the linkage (largest distance between anchors; 1 if they coincide).
    normal : ndarray (3,) or None
        The common axis direction when all revolute/helical axes are parallel
        (a planar linkage), else None.
    """

    bodies: tuple[Body, ...]
    joint_bodies: tuple[tuple[int, int], ...]
    ground: int
    tree: tuple[tuple[int, int, int, int], ...]
    anchors: np.ndarray
    axes: np.ndarray
    scale: float
    normal: np.ndarray | None


class _UnionFind:
    def __init__(self) -> None:
        self.parent: dict = {}

    def find(self, a):
        self.parent.setdefault(a, a)
        while self.parent[a] != a:
            self.parent[a] = self.parent[self.parent[a]]
            a = self.parent[a]
        return a

    def union(self, a, b) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[rb] = ra


def _drawn(mech: Mechanism) -> tuple:
    """The joints drawn: the mechanism's joints, then its mimic joints (drawing index ``n + k``)."""
    return (*mech.joints, *mech.mimics)


def _bodies_from_loops(mech: Mechanism) -> tuple[list[str], list[tuple[int, int]], int]:
    """Body names, ``(A, B)`` per joint and the ground index from the loops alone."""
    uf = _UnionFind()
    uf.find("ground")
    sides: dict[int, list[tuple]] = {}
    for l, loop in enumerate(mech.loops):
        m = len(loop.joints)
        key = lambda k: "ground" if k in (0, m) else (l, k)
        for pos, (j, s) in enumerate(zip(loop.joints, loop.signs)):
            if loop.mimic and loop.mimic[pos] >= 0:
                j = mech.n + loop.mimic[pos]          # a mimic joint is drawn as itself, not as its leader
            before, after = key(pos), key(pos + 1)
            a, b = (before, after) if s > 0 else (after, before)
            sides.setdefault(j, []).append((a, b))
    for j, occ in sides.items():
        for a, b in occ[1:]:
            uf.union(occ[0][0], a)
            uf.union(occ[0][1], b)
    roots: list = []
    jb: list[tuple[int, int]] = []
    for j in range(mech.n + len(mech.mimics)):
        if j not in sides:   # a joint in no loop: a dangling body of its own
            roots.append(("free", j))
            jb.append((roots.index(uf.find("ground")) if uf.find("ground") in roots else -1, len(roots) - 1))
            continue
        a, b = sides[j][0]
        pair = []
        for x in (uf.find(a), uf.find(b)):
            if x not in roots:
                roots.append(x)
            pair.append(roots.index(x))
        jb.append((pair[0], pair[1]))
    g = uf.find("ground")
    if g not in roots:
        roots.append(g)
    ground = roots.index(g)
    jb = [(ground if a == -1 else a, b) for a, b in jb]
    names = []
    for i, r in enumerate(roots):
        if i == ground:
            names.append("ground")
        else:
            js = sorted({_drawn(mech)[j].name for j, (a, b) in enumerate(jb) if i in (a, b)})
            names.append("link_" + "_".join(js))
    return names, jb, ground


def _anchor_on_axis(p: np.ndarray, w: np.ndarray, lines: list[tuple[np.ndarray, np.ndarray]],
                    centre: np.ndarray, tol: float) -> np.ndarray:
    """Where to draw a joint of axis ``p + t w``.

    The mean of its intersections with the non-parallel ``lines`` that meet it
    (concurrent axes of a spherical or universal joint); if none meets it, the
    point of the axis closest to ``centre``.
    """
    hits = []
    for a, u in lines:
        c = np.cross(w, u)
        nc = float(np.linalg.norm(c))
        if nc < 1e-9:
            continue                      # parallel axes meet nowhere (or everywhere)
        if abs(float((a - p) @ c)) / nc > tol:
            continue                      # skew lines
        # p + t w = a + s u  ->  t = ((a - p) x u) . (w x u) / |w x u|^2
        t = float(np.cross(a - p, u) @ c) / nc ** 2
        hits.append(p + t * w)
    if hits:
        return np.mean(hits, axis=0)
    return p + float(w @ (centre - p)) * w


def linkage_geometry(mech: Mechanism) -> LinkageGeometry:
    """Bodies, joint anchors and the placement tree of a screw model (see module docstring)."""
    m = mech.substituted() if mech.parameters else mech
    drawn = _drawn(m)
    n = len(drawn)
    Y = _drawn_screws(m)
    if all(j.bodies for j in drawn):
        names: list[str] = []
        for j in drawn:
            for b in j.bodies:
                if b not in names:
                    names.append(b)
        ground = names.index("ground") if "ground" in names else 0
        jb = [(names.index(j.bodies[0]), names.index(j.bodies[1])) for j in drawn]
    else:
        names, jb, ground = _bodies_from_loops(m)
    bodies = tuple(Body(nm, tuple(j for j, (a, b) in enumerate(jb) if i in (a, b)), i == ground)
                   for i, nm in enumerate(names))

    # spanning tree from the ground
    adj: dict[int, list[tuple[int, int, int]]] = {i: [] for i in range(len(names))}
    for j, (a, b) in enumerate(jb):
        adj[a].append((j, b, +1))
        adj[b].append((j, a, -1))
    seen = {ground}
    tree = []
    queue = deque([ground])
    while queue:
        u = queue.popleft()
        for j, v, s in adj[u]:
            if v not in seen:
                seen.add(v)
                tree.append((v, u, j, s))
                queue.append(v)

    # axes and anchors
    axes = np.zeros((n, 3))
    anchors = np.zeros((n, 3))
    rot = np.zeros(n, dtype=bool)
    for j in range(n):
        w, v = Y[j, :3], Y[j, 3:]
        nw = float(np.linalg.norm(w))
        if nw > 1e-12:
            rot[j] = True
            axes[j] = w / nw
            anchors[j] = np.cross(w, v) / nw ** 2      # point of the axis closest to the origin
        else:
            nv = float(np.linalg.norm(v))
            axes[j] = v / nv if nv > 0 else np.array([0.0, 0.0, 1.0])
    neighbours = [sorted({k for b in jb[j] for k in bodies[b].joints} - {j}) for j in range(n)]
    span = float(np.max(np.abs(anchors))) if n else 1.0
    tol = 1e-9 * max(span, 1.0)
    for _ in range(2):
        new = anchors.copy()
        for j in range(n):
            nb = neighbours[j]
            centre = anchors[nb].mean(axis=0) if nb else anchors[j]
            if rot[j]:
                lines = [(anchors[k], axes[k]) for k in nb if rot[k]]
                new[j] = _anchor_on_axis(anchors[j], axes[j], lines, centre, tol)
            else:
                rnb = [k for k in nb if rot[k]]
                new[j] = anchors[rnb].mean(axis=0) if rnb else centre
        anchors = new
    d = anchors[:, None, :] - anchors[None, :, :]
    size = float(np.max(np.linalg.norm(d, axis=2))) if n else 0.0
    scale = size if size > 1e-9 else 1.0
    normal = None
    if rot.any():
        a0 = axes[np.argmax(rot)]
        if all(abs(abs(float(axes[j] @ a0)) - 1.0) < 1e-9 for j in range(n) if rot[j]):
            normal = a0 if a0 @ np.ones(3) >= 0 else -a0
    return LinkageGeometry(bodies, tuple(jb), ground, tuple(tree), anchors, axes, scale, normal)


def _drawn_screws(m: Mechanism) -> np.ndarray:
    """Reference screws of the drawn joints (mimic joints: their own screw ``Y_m``); shape ``(n + k, 6)``."""
    YM = np.array([[float(e) for e in mi.screw] for mi in m.mimics], dtype=float).reshape(-1, 6)
    return np.vstack([m.screw_array(), YM])


def body_placements(geom: LinkageGeometry, mech: Mechanism, q: np.ndarray) -> np.ndarray:
    """Placements ``g_b(q)`` of all bodies (world from reference), shape ``(nb, 4, 4)``.

    The ground stays at the identity; bodies not connected to it (none in a
    valid model) stay at the identity too.  A mimic joint ``n + k`` of the tree
    turns by ``a x_leader`` (its value relative to the reference).
    """
    m = mech.substituted() if mech.parameters else mech
    Y = _drawn_screws(m)
    q = np.asarray(q, dtype=float)
    value = np.concatenate([q, [float(mi.multiplier) * q[mi.leader] for mi in m.mimics]])
    G = np.tile(np.eye(4), (len(geom.bodies), 1, 1))
    for body, parent, j, s in geom.tree:
        G[body] = G[parent] @ exp_screw(s * Y[j], value[j])
    return G


def joint_lines(geom: LinkageGeometry) -> list[tuple[int, int, int]]:
    """Bars to draw: ``(body, joint_a, joint_b)`` between the joints of each body.

    Bodies with up to four joints get a bar between every pair of distinct
    anchors (a triangle for a ternary link); larger bodies a closed polygon
    around their anchors.  Coincident anchors get no bar.
    """
    out = []
    tol = 1e-9 * geom.scale
    for i, b in enumerate(geom.bodies):
        js = list(b.joints)
        # one representative per distinct anchor
        reps: list[int] = []
        for j in js:
            if all(np.linalg.norm(geom.anchors[j] - geom.anchors[k]) > tol for k in reps):
                reps.append(j)
        if len(reps) < 2:
            continue
        if len(reps) <= 4:
            pairs = [(reps[a], reps[c]) for a in range(len(reps)) for c in range(a + 1, len(reps))]
        else:
            c = geom.anchors[reps].mean(axis=0)
            ang = [np.arctan2(*(geom.anchors[j] - c)[:2][::-1]) for j in reps]
            ring = [reps[k] for k in np.argsort(ang)]
            pairs = list(zip(ring, ring[1:] + ring[:1]))
        out.extend((i, a, c) for a, c in pairs)
    return out


def bar_radius(geom: LinkageGeometry) -> float:
    """Bar radius: a fraction of the linkage size, capped by the typical link length."""
    lengths = [float(np.linalg.norm(geom.anchors[a] - geom.anchors[b])) for _, a, b in joint_lines(geom)]
    typical = float(np.median(lengths)) if lengths else geom.scale
    return min(0.025 * geom.scale, 0.08 * typical)


def joint_points(mech: Mechanism, geom: LinkageGeometry, q: np.ndarray) -> np.ndarray:
    """World positions of the joint anchors at ``q`` (each carried by its first body), shape (n, 3)."""
    return drawn_points(mech, geom, q)[:mech.n]


def drawn_points(mech: Mechanism, geom: LinkageGeometry, q: np.ndarray) -> np.ndarray:
    """:func:`joint_points` of every drawn joint, the mimic joints after the joints; shape (n + k, 3)."""
    G = body_placements(geom, mech, q)
    return np.array([G[a][:3, :3] @ geom.anchors[j] + G[a][:3, 3]
                     for j, (a, _) in enumerate(geom.joint_bodies)]).reshape(-1, 3)


def view_direction(geom: LinkageGeometry) -> np.ndarray:
    """Where the camera looks from: a planar linkage face-on (slightly tilted), a spatial one obliquely."""
    if geom.normal is not None and abs(geom.normal[2]) > 0.9:
        return np.array([0.0, -0.35, 1.0])          # planar in xy: from above, slightly tilted
    if geom.normal is not None:
        return geom.normal + np.array([0.0, 0.0, 0.3])
    return np.array([0.6, -1.0, 0.7])


def robot_visuals(mech: Mechanism):
    """``(robot, visual_model)`` when the mechanism is a robot with mesh geometry, else None."""
    robot = getattr(mech, "robot", None)
    if robot is None or not hasattr(robot, "visual_model") or not hasattr(robot, "pin_configuration"):
        return None
    try:
        vm = robot.visual_model()
    except Exception as exc:   # noqa: BLE001 - meshes missing: fall back to generated geometry
        print(f"pinlocal: robot meshes unavailable ({exc}); drawing generated geometry", file=sys.stderr)
        return None
    if vm is None or len(vm.geometryObjects) == 0:
        return None
    return robot, vm
