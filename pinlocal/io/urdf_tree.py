"""A second, independent parse of a URDF joint tree (yourdfpy), compared with Pinocchio's.

``pinlocal check ROBOT.urdf`` reads the file twice: Pinocchio's parser (the
model every computation uses) and yourdfpy (a separate implementation of
the URDF format).  Both are reduced to the same neutral description of each
movable joint at ``q = 0`` (:class:`TreeJoint`): type, world placement of the
joint frame (the chain of ``<origin>`` tags), world axis, position limits and
``<mimic>`` coupling; :func:`compare_trees` lists every disagreement.  A
disagreement means one parser misreads the file (e.g. an ``rpy`` convention or
a missing limit), which no check on Pinocchio's model alone can reveal.

Conventions: placements are 4x4 world-from-joint transforms at the zero
configuration; axes are unit world vectors; absent limits (URDF's 0/0
default, continuous joints) are ``None``.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..errors import ModelError
from .pinocchio.robot import _pin, world_jacobian
from .urdf import _quiet_stderr

__all__ = ["TreeJoint", "yourdfpy_tree", "pinocchio_tree", "compare_trees", "urdf_tree_differences"]


@dataclass(frozen=True)
class TreeJoint:
    """One movable URDF joint at the zero configuration (see the module docstring).

    Attributes
    ----------
    name, type : str
        ``type`` is ``revolute``, ``continuous`` or ``prismatic``.
    placement : ndarray, shape (4, 4)
        World placement of the joint frame.
    axis : ndarray, shape (3,)
        Unit axis in the world frame.
    limits : (float, float) or None
    mimic : (str, float, float) or None
        ``(leader, multiplier, offset)``.
    """

    name: str
    type: str
    placement: np.ndarray
    axis: np.ndarray
    limits: tuple[float, float] | None
    mimic: tuple[str, float, float] | None


def _limits(lo, hi) -> tuple[float, float] | None:
    if lo is None or hi is None:
        return None
    lo, hi = float(lo), float(hi)
    if not (np.isfinite(lo) and np.isfinite(hi)) or not lo < hi or max(abs(lo), abs(hi)) > 1e10:
        return None
    return (lo, hi)


def yourdfpy_tree(path: str) -> dict[str, TreeJoint]:
    """The movable joints of URDF ``path`` as parsed by yourdfpy (meshes not loaded)."""
    import yourdfpy
    try:
        urdf = yourdfpy.URDF.load(os.fspath(path), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False, load_collision_meshes=False)
    except Exception as exc:  # noqa: BLE001 - a parser failure is bad input
        raise ModelError(f"{path}: yourdfpy cannot parse the URDF ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
    by_child = {j.child: j for j in urdf.robot.joints}
    world: dict[str, np.ndarray] = {}

    def link_pose(link: str) -> np.ndarray:
        if link in world:
            return world[link]
        j = by_child.get(link)
        pose = np.eye(4) if j is None else link_pose(j.parent) @ _origin(j)
        world[link] = pose
        return pose

    out = {}
    for j in urdf.robot.joints:
        if j.type not in ("revolute", "continuous", "prismatic"):
            continue
        M = link_pose(j.parent) @ _origin(j)
        axis = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        axis = M[:3, :3] @ (axis / np.linalg.norm(axis))
        lim = None if j.type == "continuous" or j.limit is None else _limits(j.limit.lower, j.limit.upper)
        mim = None if j.mimic is None else (j.mimic.joint, float(j.mimic.multiplier if j.mimic.multiplier is not None else 1.0),
                                             float(j.mimic.offset if j.mimic.offset is not None else 0.0))
        out[j.name] = TreeJoint(j.name, j.type, M, axis, lim, mim)
    return out


def _origin(j) -> np.ndarray:
    return np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float)


def pinocchio_tree(path: str, mimic: Mapping[str, tuple[str, float, float]] | None = None) -> dict[str, TreeJoint]:
    """The movable joints of URDF ``path`` as Pinocchio parses them (``pin.buildModelFromUrdf``, neutral configuration).

    ``mimic`` is the coupling read by pinlocal's own reader (Pinocchio's
    parser keeps mimic joints as ordinary joints in pinlocal's use).
    """
    pin = _pin()
    with _quiet_stderr():
        model = pin.buildModelFromUrdf(os.fspath(path))
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    mimic = dict(mimic or {})
    out = {}
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        short = jm.shortname()
        if jm.nv != 1:
            continue
        J = world_jacobian(model, data, jid)[:, jm.idx_v]
        prismatic = short.startswith("JointModelP")
        axis = J[3:] if prismatic else J[:3]
        kind = "prismatic" if prismatic else ("continuous" if "RUB" in short or "Unbounded" in short else "revolute")
        lim = None if kind == "continuous" else _limits(model.lowerPositionLimit[jm.idx_q],
                                                          model.upperPositionLimit[jm.idx_q])
        name = model.names[jid]
        out[name] = TreeJoint(name, kind, np.array(data.oMi[jid].homogeneous), axis / np.linalg.norm(axis), lim,
                              mimic.get(name))
    return out


def compare_trees(ref: Mapping[str, TreeJoint], other: Mapping[str, TreeJoint], tol: float = 1e-9,
                  labels: tuple[str, str] = ("yourdfpy", "Pinocchio")) -> list[str]:
    """Disagreements between two parsed joint trees, one line each (``[]``: they agree).

    Compared per joint: presence, type, joint-frame origin (the point on the
    axis, and the full placement for prismatic joints' frames is not needed:
    the axis line is what the kinematics uses), axis direction, limits,
    mimic coupling.  ``tol`` is absolute (lengths in the file's unit, radians).
    """
    a, b = labels
    out = []
    for name in sorted(set(ref) | set(other)):
        if name not in other:
            out.append(f"joint '{name}': movable in {a}, absent or fixed in {b}")
            continue
        if name not in ref:
            out.append(f"joint '{name}': movable in {b}, absent or fixed in {a}")
            continue
        r, o = ref[name], other[name]
        if r.type != o.type:
            out.append(f"joint '{name}': type {r.type} ({a}) vs {o.type} ({b})")
        dp = float(np.max(np.abs(r.placement[:3, 3] - o.placement[:3, 3])))
        if dp > tol:
            out.append(f"joint '{name}': origin differs by {dp:.3g} ({a} {np.round(r.placement[:3, 3], 6).tolist()}, "
                       f"{b} {np.round(o.placement[:3, 3], 6).tolist()})")
        da = float(np.max(np.abs(r.axis - o.axis)))
        if da > tol:
            out.append(f"joint '{name}': axis {np.round(r.axis, 6).tolist()} ({a}) vs {np.round(o.axis, 6).tolist()} ({b})")
        if (r.limits is None) != (o.limits is None) or (
                r.limits is not None and max(abs(r.limits[0] - o.limits[0]), abs(r.limits[1] - o.limits[1])) > tol):
            out.append(f"joint '{name}': limits {r.limits} ({a}) vs {o.limits} ({b})")
        if (r.mimic is None) != (o.mimic is None) or (r.mimic is not None and (
                r.mimic[0] != o.mimic[0] or abs(r.mimic[1] - o.mimic[1]) > tol or abs(r.mimic[2] - o.mimic[2]) > tol)):
            out.append(f"joint '{name}': mimic {r.mimic} ({a}) vs {o.mimic} ({b})")
    return out


def urdf_tree_differences(mech, tol: float = 1e-9) -> tuple[int, tuple[str, ...]]:
    """``(movable joints, differences)`` between yourdfpy's and Pinocchio's reading of ``mech.source``.

    The mimic couplings on the Pinocchio side are those of the mechanism
    (read by pinlocal's own URDF pre-parser), so yourdfpy checks them too.
    """
    mimic = {mi.name: (mech.joints[mi.leader].name, float(mi.multiplier), float(mi.offset)) for mi in mech.mimics}
    ref = yourdfpy_tree(mech.source)
    return len(ref), tuple(compare_trees(ref, pinocchio_tree(mech.source, mimic), tol))
