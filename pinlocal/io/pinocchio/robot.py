"""The Pinocchio side of a robot mechanism: the ``pin.Model`` wrapper, its closures, charts and world screws.

A :class:`RobotModel` is stored on ``Mechanism.robot`` by :func:`pinlocal.io.pinocchio.from_pinocchio`:
``robot.model``, ``robot.pin_configuration(q)`` (the mechanism's joint values as Pinocchio's
configuration vector), ``robot.constraint_models()``, ``robot.visual_model()`` (meshes, for
meshcat), ``robot.closures`` (frames and reference placements).  :func:`world_screws` evaluates
the product of exponentials along the tree (what ``pin.getJointJacobian(..., WORLD)`` returns,
omega first).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Literal, Sequence

import numpy as np

from ...errors import UnsupportedError
from ...mechanism import Mechanism
from ...screws import Ad, exp_screw, from_pinocchio as _swap

__all__ = ["Closure", "JointMap", "RobotModel", "world_screws", "mimic_world_screws", "path_transform",
           "world_jacobian", "native_mimic_screw"]

def _pin():
    try:
        import pinocchio as pin
    except ImportError:  # pragma: no cover - pin is a dependency
        raise UnsupportedError("Pinocchio (pip package 'pin') is not installed") from None
    return pin


# ---------------------------------------------------------------- metadata

ClosureKind = Literal["6d", "3d"]
"""``6d``: two frames coincide as placements; ``3d``: their origins coincide."""
JointKind = Literal["revolute", "unbounded", "prismatic", "helical", "spherical", "zyx", "universal", "closure"]
"""Where a mechanism joint lives in the ``pin.Model`` (:class:`JointMap`)."""


@dataclass(frozen=True, eq=False)
class Closure:
    """One loop closure of a robot: frame A must coincide with frame B.

    Attributes
    ----------
    name : str
        Loop name (also the :class:`Loop` name).
    kind : {"6d", "3d"}
        ``6d``: the frames coincide as placements; ``3d``: their origins coincide.
    joint1, joint2 : int
        Pinocchio joint ids carrying frame A and frame B.
    placement1, placement2 : ndarray, shape (4, 4)
        Placement of A (B) in the frame of ``joint1`` (``joint2``).
    frames : (str, str)
        Frame names as given by the user (for messages).
    world_A0, world_B0 : ndarray, shape (4, 4)
        ``M_A0``, ``M_B0``: world placements of A and B at ``q = 0``.
    path_A, path_B : tuple of int
        Mechanism joints from the root to frame A (to frame B, including the
        closure's spherical joint for ``3d``), in chain order.
    """

    name: str
    kind: ClosureKind
    joint1: int
    placement1: np.ndarray
    joint2: int
    placement2: np.ndarray
    frames: tuple[str, str]
    world_A0: np.ndarray
    world_B0: np.ndarray
    path_A: tuple[int, ...]
    path_B: tuple[int, ...]


@dataclass(frozen=True)
class JointMap:
    """Where mechanism joint ``i`` lives in the ``pin.Model``.

    ``kind`` is ``revolute``, ``unbounded`` (q = cos, sin), ``prismatic``,
    ``helical``, ``spherical`` (quaternion; component ``index`` of an x-y-z
    chart), ``zyx`` (``JointModelSphericalZYX``, component ``index``),
    ``universal`` (component ``index``) or ``closure`` (a joint of a ``3d``
    closure's spherical joint, not in the ``pin.Model``; ``pin_joint`` is 0).
    """

    pin_joint: int
    kind: JointKind
    index: int = 0


@dataclass(frozen=True, eq=False)
class RobotModel:
    """The Pinocchio side of a robot mechanism (stored on ``Mechanism.robot``).

    Attributes
    ----------
    model : pin.Model
        The kinematic tree (after FIXED/SPHERICAL/UJOINT substitutions).
    closures : tuple of Closure
    joint_map : tuple of JointMap
        One per mechanism joint.
    tree_paths : tuple of tuple of int
        For each mechanism joint, the mechanism joints from the root to it
        (inclusive) in chain order: its world screw at ``q`` is
        ``Ad(prod exp(q_k Y_k)) Y_i`` over that path.
    spherical_groups : tuple of tuple of int
        Mechanism joints that together form one spherical joint.
    source : str
        The file the model came from ("" for Python objects).
    geometry : callable or None
        ``geometry(pin.GeometryType.VISUAL)`` builds the geometry model of
        ``model`` (meshes resolved), used by :meth:`visual_model`.
    charts : dict
        Spherical triples re-based by :func:`pinlocal.assembly.rebase_triple`:
        group -> ``(R, axes, theta)``; the triple's rotation (world frame at the
        reference) is ``prod_k exp(y_k axes_k) R`` in its new variables ``y``
        (``theta``: the original angles at the re-basing point).
    mimic_paths : tuple of tuple of int
        For each mimic joint (``Mechanism.mimics``), its tree path like
        :attr:`tree_paths`; entries ``-(k+1)`` in any path stand for mimic ``k``.
    mimic_map : tuple of (int, int, float, float)
        Mimic joints that the ``pin.Model`` holds as ordinary joints:
        ``(pin joint, leader variable, multiplier, offset)``; their Pinocchio
        value is ``multiplier * q_leader + offset``.
    """

    model: Any
    closures: tuple[Closure, ...]
    joint_map: tuple[JointMap, ...]
    tree_paths: tuple[tuple[int, ...], ...]
    spherical_groups: tuple[tuple[int, ...], ...] = ()
    source: str = ""
    geometry: Callable[[Any], Any] | None = None
    charts: dict = field(default_factory=dict)
    mimic_paths: tuple = ()
    mimic_map: tuple = ()

    def original_configuration(self, q: Sequence[float]) -> np.ndarray:
        """Joint values in the loader's original charts (undoing :attr:`charts`); shape ``(n,)``."""
        q = np.array(q, dtype=float)
        for g, (R, axes, theta) in self.charts.items():
            Rw = np.eye(3)
            for k, i in enumerate(g):
                Rw = Rw @ _rot(axes[k], q[i])
            q[list(g)] = _euler_solve(axes, Rw @ R, theta)
        return q

    def pin_configuration(self, q: Sequence[float]) -> np.ndarray:
        """Pinocchio configuration vector (shape ``(model.nq,)``) of mechanism joint values ``q`` (shape ``(n,)``)."""
        pin = _pin()
        q = self.original_configuration(q)
        out = pin.neutral(self.model).copy()
        groups: dict[int, list[tuple[int, float]]] = {}
        for i, jm in enumerate(self.joint_map):
            if jm.kind == "closure":
                continue
            iq = self.model.joints[jm.pin_joint].idx_q
            if jm.kind in ("revolute", "prismatic", "helical", "zyx", "universal"):
                out[iq + jm.index] = q[i]
            elif jm.kind == "unbounded":
                out[iq], out[iq + 1] = math.cos(q[i]), math.sin(q[i])
            elif jm.kind == "spherical":
                groups.setdefault(jm.pin_joint, []).append((jm.index, q[i]))
        for jid, comps in groups.items():
            R = np.eye(3)
            for index, value in sorted(comps):
                R = R @ _rot(np.eye(3)[index], value)
            iq = self.model.joints[jid].idx_q
            out[iq:iq + 4] = pin.Quaternion(R).coeffs()
        for jid, leader, a, b in self.mimic_map:
            iq, value = self.model.joints[jid].idx_q, a * q[leader] + b
            if self.model.joints[jid].nq == 1:
                out[iq] = value
            else:
                out[iq], out[iq + 1] = math.cos(value), math.sin(value)
        return out

    def velocity_columns(self) -> list[int | None]:
        """Index in Pinocchio's velocity vector of each mechanism joint (``None``: a closure's spherical joint).

        Column ``velocity_columns()[i]`` of a (swapped, omega-first) Pinocchio Jacobian is the twist of
        mechanism joint ``i`` when its variable is Pinocchio's (see :meth:`chart_spans` otherwise).
        """
        return [None if jm.kind == "closure" else self.model.joints[jm.pin_joint].idx_v + jm.index
                for jm in self.joint_map]

    def chart_spans(self) -> dict[int, list[int]]:
        """Joints whose variables are not Pinocchio's: joint -> the mechanism joints spanning the same screws.

        Re-based spherical triples (:attr:`charts`) and quaternion spherical joints: the columns of
        Pinocchio's Jacobian for these joints span the same screw space as the mechanism's screws,
        in another basis, so a mechanism screw is compared with (or mapped through) its least-squares
        combination of those columns.
        """
        span: dict[int, list[int]] = {}
        for g in self.charts:
            for i in g:
                span[i] = list(g)
        for i, jm in enumerate(self.joint_map):
            if jm.kind == "spherical":
                span[i] = [k for k, o in enumerate(self.joint_map) if o.pin_joint == jm.pin_joint]
        return span

    def constraint_models(self) -> list:
        """The closures as Pinocchio ``RigidConstraintModel`` (CONTACT_3D / CONTACT_6D, LOCAL)."""
        pin = _pin()
        out = []
        for c in self.closures:
            kind = pin.ContactType.CONTACT_3D if c.kind == "3d" else pin.ContactType.CONTACT_6D
            cm = pin.RigidConstraintModel(kind, self.model, c.joint1, pin.SE3(c.placement1),
                                          c.joint2, pin.SE3(c.placement2), pin.ReferenceFrame.LOCAL)
            cm.name = c.name
            out.append(cm)
        return out

    def visual_model(self):
        """Visual ``pin.GeometryModel`` of :attr:`model` (meshes), or ``None`` when unavailable."""
        if self.geometry is None:
            return None
        return self.geometry(_pin().GeometryType.VISUAL)


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    return exp_screw(np.concatenate([np.asarray(axis, dtype=float), np.zeros(3)]), angle)[:3, :3]


def _so3_log(R: np.ndarray) -> np.ndarray:
    c = max(-1.0, min(1.0, (np.trace(R) - 1) / 2))
    th = math.acos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2
    if th < 1e-9:
        return v
    if math.pi - th < 1e-6:
        # near pi: axis from the symmetric part
        B = (R + np.eye(3)) / 2
        k = int(np.argmax(np.diag(B)))
        ax = B[:, k] / math.sqrt(max(B[k, k], 1e-300))
        return th * ax / np.linalg.norm(ax)
    return th / math.sin(th) * v


def _euler_solve(axes: np.ndarray, R: np.ndarray, theta0: np.ndarray) -> np.ndarray:
    """Angles ``theta`` with ``prod_k exp(theta_k axes_k) = R`` (Newton from ``theta0``; three concurrent axes)."""
    th = np.array(theta0, dtype=float)
    for _ in range(50):
        E = np.eye(3)
        cols = []
        for k in range(len(th)):
            cols.append(E @ axes[k])
            E = E @ _rot(axes[k], th[k])
        err = _so3_log(R @ E.T)
        if float(np.max(np.abs(err))) < 1e-14:
            break
        th = th + np.linalg.lstsq(np.stack(cols, 1), err, rcond=None)[0]
    return th


def _homog(M) -> np.ndarray:
    return np.array(M.homogeneous, dtype=float)


# ------------------------------------------------ Pinocchio's Jacobians, omega first

def world_jacobian(model, data, jid: int) -> np.ndarray:
    """Pinocchio's world-frame Jacobian of joint ``jid``, rows converted to omega first; shape ``(6, model.nv)``.

    Needs ``pin.computeJointJacobians(model, data, q)`` first.  Joint 0 (the universe): zeros.
    This is the one place where Pinocchio's linear-first Jacobian rows are swapped.
    """
    if jid == 0:
        return np.zeros((6, model.nv))
    pin = _pin()
    return _swap(np.array(pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)).reshape(6, -1))


def native_mimic_screw(model, data, jid: int, leader: int, multiplier: float) -> np.ndarray:
    """World screw (omega first, shape ``(6,)``) of a native ``JointModelMimic`` ``jid`` following ``leader``.

    Pinocchio folds ``multiplier * S_m`` into the leader's column (chain rule): ``S_m`` is the
    leader's column in the mimic's Jacobian minus that in its parent's, over the multiplier.
    """
    col = model.joints[leader].idx_v
    J, Jp = world_jacobian(model, data, jid), world_jacobian(model, data, model.parents[jid])
    return (J[:, col] - Jp[:, col]) / multiplier


# ------------------------------------------------------ world screws (POE)

def world_screws(mech: Mechanism, q: Sequence[float] | None = None) -> np.ndarray:
    """World-frame screws ``S_i(q) = Ad(prod_{k <= i} exp(q_k Y_k)) Y_i`` along the tree; shape ``(n, 6)``.

    Needs ``mech.robot`` (the tree); this is what Pinocchio's
    ``getJointJacobian(..., WORLD)`` returns, omega first.
    """
    robot = mech.robot
    if not isinstance(robot, RobotModel):
        raise UnsupportedError(f"{mech.source or mech.name}: world screws need a kinematic tree (a robot model)")
    Y = mech.screw_array()
    q = mech.configuration(q)
    out = np.empty((mech.n, 6))
    for i, path in enumerate(robot.tree_paths):
        out[i] = Ad(path_transform(mech, path, q)) @ Y[i]
    return out


def mimic_world_screws(mech: Mechanism, q: Sequence[float] | None = None) -> np.ndarray:
    """World screws ``S_m(q)`` of the mimic joints along the tree; shape ``(len(mech.mimics), 6)``."""
    robot = mech.robot
    q = mech.configuration(q)
    out = np.empty((len(mech.mimics), 6))
    for k, (mi, path) in enumerate(zip(mech.mimics, robot.mimic_paths)):
        out[k] = Ad(path_transform(mech, path, q)) @ np.array([float(e) for e in mi.screw])
    return out


def path_transform(mech: Mechanism, path: Sequence[int], q: np.ndarray) -> np.ndarray:
    """``prod exp(q_k Y_k)`` along a tree path (entries ``-(k+1)``: mimic ``k``, ``exp(a q_leader Y_m)``)."""
    Y = mech.screw_array()
    g = np.eye(4)
    for k in path:
        if k >= 0:
            g = g @ exp_screw(Y[k], q[k])
        else:
            mi = mech.mimics[-k - 1]
            g = g @ exp_screw(np.array([float(e) for e in mi.screw]), float(mi.multiplier) * q[mi.leader])
    return g
