"""Pinocchio models as mechanisms, and the Pinocchio cross-check (SPEC 2, 4.3).

``from_pinocchio(model, constraint_models)`` turns a kinematic tree
(``pin.Model``) plus loop-closure constraints into a :class:`Mechanism`:

* every 1-DOF joint of the tree (revolute, unbounded revolute, prismatic,
  helical; aligned or unaligned) is one joint variable; its reference screw
  ``Y_i`` is the world-frame column of Pinocchio's joint Jacobian at the
  neutral configuration (linear first in Pinocchio, converted to omega
  first with :func:`pinlocal.screws.from_pinocchio`);
* a spherical joint (``JointModelSpherical``, ``JointModelSphericalZYX``)
  becomes three revolute joints with concurrent axes, a universal joint
  (``JointModelUniversal``) two; their names get ``_rx``/``_ry``/``_rz``
  (``_r1``/``_r2`` for axes that are not a local coordinate axis);
* a closure (constraint) between frame A (on joint ``joint1_id``) and
  frame B (on ``joint2_id``) is one fundamental cycle: the path from A up
  the tree to the last common ancestor (sign -1) and down to B (sign +1).
  With ``P_X(q)`` the product of exponentials from the root to frame X and
  ``M_X0`` its placement at ``q = 0``, the loop is
  ``f_l(q) = P_A(q)^-1 P_B(q) C_l`` with ``C_l = M_B0 M_A0^-1``
  (:attr:`pinlocal.mechanism.Loop.closure`), so ``f_l = I`` exactly when the
  two frames coincide; the joints above the common ancestor cancel.
  A ``3d`` closure (only the origins coincide) gets a spherical joint at
  frame B's origin: three revolute joints ``<loop>_sx``, ``_sy``, ``_sz``
  along the world axes, after which the closure is rigid (SPEC 2).
* other joints (free-flyer, planar, translation, ellipsoid, composite,
  mimic) are refused with one line naming the joint.

The ``pin.Model`` stays reachable through ``mechanism.robot``, a
:class:`RobotModel`: ``robot.model``, ``robot.pin_configuration(q)`` (the
mechanism's joint values as Pinocchio's configuration vector),
``robot.constraint_models()``, ``robot.visual_model()`` (meshes, for
meshcat), ``robot.closures`` (frames and reference placements).

Screw models without a URDF get a Pinocchio model of their open chains from
:func:`build_pinocchio_model`, so that :func:`check` works for every model.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
import sympy as sp

from ..errors import ModelError, UnsupportedError
from ..mechanism import Joint, Loop, Mechanism, Mimic
from ..screws import Ad, exp_screw, from_pinocchio as _swap, inverse_transform
from ..validate import check_numbers, one_line

__all__ = ["Closure", "JointMap", "RobotModel", "ChainModel", "from_pinocchio", "pinocchio_model",
           "build_pinocchio_model", "world_screws", "CheckResult", "check"]

# Pinocchio joint short names by kind.  Helical joints (HX/HY/HZ,
# HelicalUnaligned) exist since Pinocchio 3.
_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_UNBOUNDED = {"JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}
_HELICAL = {"JointModelHX", "JointModelHY", "JointModelHZ", "JointModelHelicalUnaligned"}
_SPHERICAL = {"JointModelSpherical": "spherical", "JointModelSphericalZYX": "zyx",
              "JointModelUniversal": "universal"}

# entries below this (relative to the model's largest screw entry) are
# floating noise of the rpy -> rotation conversion and are set to zero
_SNAP = 1e-13


def _pin():
    try:
        import pinocchio as pin
    except ImportError:  # pragma: no cover - pin is a dependency
        raise UnsupportedError("Pinocchio (pip package 'pin') is not installed") from None
    return pin


# ---------------------------------------------------------------- metadata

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
    kind: str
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
    kind: str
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


def pinocchio_model(mechanism: Mechanism):
    """The ``pin.Model`` behind a robot mechanism, or one built from the screws (:func:`build_pinocchio_model`)."""
    if isinstance(mechanism.robot, RobotModel):
        return mechanism.robot.model
    return build_pinocchio_model(mechanism).model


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


# ---------------------------------------------------------------- reader

def _classify(model, jid: int, where: str) -> tuple[str, int]:
    """``(kind, number of mechanism joints)`` of Pinocchio joint ``jid``; refuses unsupported joints."""
    short = model.joints[jid].shortname()
    if short in _REVOLUTE:
        return "revolute", 1
    if short in _UNBOUNDED:
        return "unbounded", 1
    if short in _PRISMATIC:
        return "prismatic", 1
    if short in _HELICAL:
        return "helical", 1
    if short in _SPHERICAL:
        kind = _SPHERICAL[short]
        return kind, 2 if kind == "universal" else 3
    label = {"JointModelFreeFlyer": "floating", "JointModelPlanar": "planar"}.get(short, short)
    raise ModelError(f"{where}: joint '{model.names[jid]}' has unsupported type {label} "
                     "(only revolute, continuous, prismatic, helical, spherical, universal joints are lower pairs here)")


def _axis_suffix(w: np.ndarray, R: np.ndarray, k: int, used: set) -> str:
    """``_rx``/``_ry``/``_rz`` when world axis ``w`` is a coordinate axis of the joint frame ``R``, else ``_r<k+1>``."""
    local = R.T @ w
    for c, name in enumerate("xyz"):
        if abs(abs(local[c]) - 1.0) < 1e-9 and f"_r{name}" not in used:
            return f"_r{name}"
    return f"_r{k + 1}"


def _body_names(model) -> list[str]:
    """Name of the body moved by each Pinocchio joint (its first BODY frame; joint 0: the root link)."""
    pin = _pin()
    names = [None] * model.njoints
    for f in model.frames:
        if f.type == pin.FrameType.BODY and names[f.parentJoint] is None:
            names[f.parentJoint] = f.name
    for j in range(model.njoints):
        if names[j] is None:
            names[j] = "ground" if j == 0 else f"{model.names[j]}_body"
    return names


@dataclass
class _Tree:
    """What the reader collects from the tree before the screws are rounded (internal)."""

    joints: list = field(default_factory=list)          # Joint without screws
    jmap: list = field(default_factory=list)
    raw: list = field(default_factory=list)             # float screws of the joints, then of the closures' spheres
    per_pin: list = field(default_factory=list)         # per Pinocchio joint: mechanism indices, or -(k+1) for mimic k
    groups: list = field(default_factory=list)
    mimics: list = field(default_factory=list)          # (name, type, raw screw, pin leader, a, b, bodies, pin id, native)
    limits: list = field(default_factory=list)


def _joint_type(kind: str, Y: np.ndarray) -> str:
    if kind == "helical":
        return "helical"
    if kind == "prismatic" or float(np.linalg.norm(Y[:3])) == 0.0:
        return "prismatic"
    return "revolute"


def _limit(model, jid: int, k: int = 0) -> tuple[float, float] | None:
    """``(lower, upper)`` of component ``k`` of 1-DOF joint ``jid``, ``None`` when absent (URDF's 0/0 default, infinite)."""
    iq = model.joints[jid].idx_q + k
    lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
    if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi or max(abs(lo), abs(hi)) > 1e10:
        return None
    return (lo, hi)


def _mimic_spec(model, jid: int, mimic: dict, where: str):
    """``(leader pin id, multiplier, offset, native)`` when Pinocchio joint ``jid`` is a mimic joint, else None."""
    short = model.joints[jid].shortname()
    if short == "JointModelMimic":
        jm = model.joints[jid].extract()
        ids = list(model.mimicking_joints)
        leader = int(list(model.mimicked_joints)[ids.index(jid)])
        return leader, float(jm.scaling), float(jm.offset), True
    name = model.names[jid]
    if name not in mimic:
        return None
    lname, a, b = mimic[name]
    if not model.existJointName(lname):
        raise ModelError(f"{where}: joint '{name}' mimics '{lname}', which is not a joint of the model")
    return model.getJointId(lname), float(a), float(b), False


def _reference(model, mimic: dict, where: str) -> np.ndarray:
    """Pinocchio configuration of the reference ``q = 0``: neutral, mimic joints at their offsets."""
    pin = _pin()
    q = pin.neutral(model).copy()
    for name, (_, _, b) in mimic.items():
        if not model.existJointName(name):
            raise ModelError(f"{where}: mimic joint '{name}' is not a joint of the model")
        jid = model.getJointId(name)
        if b and model.joints[jid].nq == 1:
            q[model.joints[jid].idx_q] = b
        elif b:
            q[model.joints[jid].idx_q:model.joints[jid].idx_q + 2] = (math.cos(b), math.sin(b))
    return q


def _read_tree(model, data, bodies, mimic: dict, where: str) -> _Tree:
    """Joints, screws, limits and mimic joints of the tree at the reference (see :func:`from_pinocchio`)."""
    pin = _pin()
    t = _Tree(per_pin=[[] for _ in range(model.njoints)])
    for jid in range(1, model.njoints):
        spec = _mimic_spec(model, jid, mimic, where)
        J = np.array(pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)).reshape(6, -1)
        parent_body, jname = bodies[model.parents[jid]], model.names[jid]
        if spec is not None:
            leader, a, b, native = spec
            if a == 0:
                raise ModelError(f"{where}: mimic joint '{jname}' has multiplier 0 (a fixed joint: write it so)")
            if native:
                # Pinocchio folds a * S_m into the leader's column (chain rule): take it out again
                col = model.joints[leader].idx_v
                par = model.parents[jid]
                Jp = (np.array(pin.getJointJacobian(model, data, par, pin.ReferenceFrame.WORLD)).reshape(6, -1)
                      if par else np.zeros_like(J))
                Y = _swap(J[:, col] - Jp[:, col]) / a
                kind, lim = "revolute", None
            else:
                kind, count = _classify(model, jid, where)
                if count != 1:
                    raise ModelError(f"{where}: mimic joint '{jname}' is not a 1-DOF joint")
                Y = _swap(J[:, model.joints[jid].idx_v])
                lim = _limit(model, jid) if kind != "unbounded" else None
            t.per_pin[jid].append(-(len(t.mimics) + 1))
            t.mimics.append((jname, _joint_type(kind, Y), Y, leader, a, b, (parent_body, bodies[jid]), jid, native, lim))
            continue
        kind, count = _classify(model, jid, where)
        iv = model.joints[jid].idx_v
        R = np.array(data.oMi[jid].rotation)
        used: set = set()
        for k in range(count):
            Y = _swap(J[:, iv + k])
            if count == 1:
                jn, jtype = jname, _joint_type(kind, Y)
                bb = (parent_body, bodies[jid])
                t.limits.append(_limit(model, jid) if kind in ("revolute", "prismatic", "helical") else None)
            else:
                suffix = _axis_suffix(Y[:3], R, k, used)
                used.add(suffix)
                jn, jtype = jname + suffix, "revolute"
                first = parent_body if k == 0 else f"{jname}#{k}"
                bb = (first, bodies[jid] if k == count - 1 else f"{jname}#{k + 1}")
                t.limits.append(None)
            t.per_pin[jid].append(len(t.joints))
            t.raw.append(Y)
            t.joints.append(Joint(jn, jtype, (), bb))
            t.jmap.append(JointMap(jid, kind, k))
        if count > 1 and kind != "universal":
            t.groups.append(tuple(t.per_pin[jid]))
    return t


def _closure_loops(model, data, bodies, t: _Tree, constraint_models, closure_names, where: str, path_to):
    """One :class:`Closure` and one loop sequence ``[(entry, sign)]`` per constraint (see :func:`from_pinocchio`)."""
    closures: list[Closure] = []
    loops: list[tuple[str, list, np.ndarray]] = []
    tree_extra: list[tuple[int, ...]] = []
    for c, cm in enumerate(constraint_models):
        kind, (j1, M1), (j2, M2) = _constraint_frames(cm, where, c)
        frames = tuple(closure_names[c]) if closure_names is not None else (
            f"frame on {model.names[j1]}", f"frame on {model.names[j2]}")
        lname = getattr(cm, "name", "") or (f"{frames[0]}-{frames[1]}" if closure_names is not None else f"loop{c + 1}")
        if any(l[0] == lname for l in loops):
            lname = f"{lname}#{c + 1}"
        if j1 == j2:
            raise ModelError(f"{where}: closure {c + 1} ({frames[0]}, {frames[1]}): both frames are on the same "
                             f"body '{bodies[j1]}' (after merging fixed joints); a loop needs joints between them")
        MA0 = _homog(data.oMi[j1]) @ M1
        MB0 = _homog(data.oMi[j2]) @ M2
        sup1, sup2 = list(model.supports[j1]), list(model.supports[j2])
        common = 0
        while common < min(len(sup1), len(sup2)) and sup1[common] == sup2[common]:
            common += 1
        seq: list[tuple[int, int]] = []
        for a in reversed(sup1[common:]):
            seq.extend((i, -1) for i in reversed(t.per_pin[a]))
        for b in sup2[common:]:
            seq.extend((i, 1) for i in t.per_pin[b])
        path_B = path_to(j2)
        MB = MB0
        if kind == "3d":
            # spherical joint at B's origin, axes along the world axes; the
            # frame after it starts with A's orientation (SPEC 2)
            p = MB0[:3, 3]
            sph = []
            prev = bodies[j2]
            for k, ax in enumerate("xyz"):
                e = np.eye(3)[k]
                t.raw.append(np.concatenate([e, np.cross(p, e)]))
                nxt = f"{lname}#s{k + 1}"
                t.joints.append(Joint(f"{lname}_s{ax}", "revolute", (), (prev, nxt)))
                t.jmap.append(JointMap(0, "closure", k))
                t.limits.append(None)
                prev = nxt
                sph.append(len(t.joints) - 1)
            tree_extra.extend(tuple(path_B + sph[:k + 1]) for k in range(3))
            seq.extend((i, 1) for i in sph)
            path_B = path_B + sph
            t.groups.append(tuple(sph))
            MB = MB0.copy()
            MB[:3, :3] = MA0[:3, :3]
        C = MB @ inverse_transform(MA0)
        closures.append(Closure(lname, kind, j1, M1, j2, M2, frames, MA0, MB0, tuple(path_to(j1)), tuple(path_B)))
        loops.append((lname, seq, C))
    return closures, loops, tree_extra


def _rounded(raw: Sequence[np.ndarray], exact: bool | None, where: str, scale: float) -> tuple[list, bool]:
    """Screws as sympy entries: exact dyadic rationals when all are short binary fractions (or ``exact``)."""
    snapped = [np.where(np.abs(y) < _SNAP * scale, 0.0, y) for y in raw]
    if exact is None:
        exact = all(_dyadic(float(v)) is not None for y in snapped for v in y)
    screws = []
    for y in snapped:
        if exact:
            vals = [_dyadic(float(v)) for v in y]
            if any(v is None for v in vals):
                raise ModelError(f"{where}: exact=True but a screw entry is not a short binary fraction")
            screws.append(tuple(vals))
        else:
            screws.append(tuple(sp.Float(float(v), 17) if v != 0 else sp.Integer(0) for v in y))
    return screws, exact


def _mimic_joints(model, t: _Tree, screws: Sequence[tuple], where: str) -> list[Mimic]:
    """:class:`Mimic` entries of the tree's mimic joints (leaders resolved to mechanism variables)."""
    index_of = {jm.pin_joint: i for i, jm in enumerate(t.jmap) if jm.kind != "closure" and jm.index == 0}
    out = []
    for k, (mname, mtype, _, leader, a, b, mb, _, _, lim) in enumerate(t.mimics):
        if leader not in index_of or t.jmap[index_of[leader]].kind not in ("revolute", "unbounded", "prismatic", "helical"):
            raise ModelError(f"{where}: mimic joint '{mname}' follows '{model.names[leader]}', which is not a "
                             "1-DOF joint of the model (a mimic of a mimic, or a multi-DOF joint)")
        mult = _dyadic(a)
        out.append(Mimic(mname, mtype, screws[k], index_of[leader], mult if mult is not None else sp.Float(a, 17),
                         b, mb, lim))
    return out


def _loops(loop_seqs, mimics: Sequence[Mimic]) -> list[Loop]:
    """Loops from ``(name, [(entry, sign)], C)``: entries ``-(k+1)`` are mimic ``k`` on its leader's variable."""
    def entry(i: int) -> tuple[int, int]:
        return (i, -1) if i >= 0 else (mimics[-i - 1].leader, -i - 1)

    loops = []
    for lname, seq, C in loop_seqs:
        ent = [entry(i) for i, _ in seq]
        mim = tuple(m for _, m in ent) if any(m >= 0 for _, m in ent) else ()
        loops.append(Loop(lname, tuple(v for v, _ in ent), tuple(sg for _, sg in seq),
                          tuple(tuple(float(x) for x in row) for row in C), mim))
    return loops


def from_pinocchio(model, constraint_models: Sequence[Any] = (), name: str | None = None,
                   actuated: Sequence[str] | Any = (), source: str = "", description: str = "",
                   closure_names: Sequence[tuple[str, str]] | None = None,
                   geometry: Callable[[Any], Any] | None = None, exact: bool | None = None,
                   mimic: dict | None = None, fix_base: bool = False) -> Mechanism:
    """Mechanism of a ``pin.Model`` with loop-closure constraints (SPEC 4.3).

    Parameters
    ----------
    model : pin.Model
        Kinematic tree; its neutral configuration is the reference ``q = 0``.
        ``JointModelMimic`` joints (``pin.transformJointIntoMimic``, URDF
        parsed with ``mimic=True``) become mimic joints.
    constraint_models : sequence, dict or pair
        Constraints as Pinocchio 4 hands them out (:func:`constraint_list`: lists of
        Rigid (3D/6D), PointAnchor (3d), FrameAnchor (6d) or generic ConstraintModel, the
        pair of ``buildModelAndConstraintsFromMJCF``, the dict of ``buildModelsAndConstraintsFromMJCF``).
        Each closes one loop between ``joint1``/``placement1`` (frame A) and
        ``joint2``/``placement2`` (frame B); desired offsets are refused.
    name, source, description : str
    actuated : sequence of str or ActuationModel
        Actuated joint names (joints of ``model``), or Gepetto's
        ``ActuationModel`` (its ``mot_joints_names`` / ``idMotJoints``).
    closure_names : sequence of (str, str), optional
        Frame names of each closure, for loop names and messages.
    geometry : callable, optional
        ``geometry(geometry_type) -> pin.GeometryModel`` for :meth:`RobotModel.visual_model`.
    exact : bool, optional
        Store the screws as exact rationals.  Default: exactly when every
        entry is a short binary fraction (``k / 2**m``, ``m <= 12``, as for
        a model written with integer or half-integer coordinates and axis-aligned
        frames), so that such models are analysed exactly like TOML models.
    mimic : dict, optional
        ``{mimic joint: (leader joint, multiplier, offset)}`` for coupled
        joints that the ``pin.Model`` holds as ordinary joints (the URDF
        reader passes its ``<mimic>`` tags: Pinocchio's own mimic joints need
        the leader before the mimic in the tree order, which e.g. Talos'
        grippers do not satisfy).
    fix_base : bool
        A free-flyer root joint is fixed at its neutral placement (the model's
        reference); without it such a root is refused.

    Returns
    -------
    Mechanism
        Joints in Pinocchio's joint order (spherical/universal joints expanded
        in place, closure spherical joints last), one loop per constraint,
        mimic joints in ``mechanism.mimics``, joint limits in
        ``mechanism.limits``, ``robot`` a :class:`RobotModel`.

    Examples
    --------
    >>> import pinocchio as pin
    >>> m = pin.Model()
    >>> j = m.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "a")
    >>> from_pinocchio(m).screw_array().tolist()
    [[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]]
    """
    pin = _pin()
    where = source or name or "pin.Model"
    constraint_models = constraint_list(constraint_models, where)
    model, constraint_models = _fixed_base(model, constraint_models, fix_base, where)
    actuated = actuated_names(actuated, model, where)
    mimic = dict(mimic or {})
    data = model.createData()
    qref = _reference(model, mimic, where)
    pin.computeJointJacobians(model, data, qref)
    pin.updateFramePlacements(model, data)
    bodies = _body_names(model)
    t = _read_tree(model, data, bodies, mimic, where)

    # revolute triples written in the URDF as a ball joint; actuated ones are
    # real joints whose Euler singularity is physical, so they are left alone
    t.groups.extend(g for g in _revolute_triples(model, t.per_pin, t.raw, t.jmap)
                    if not any(t.joints[i].name in actuated for i in g))

    def path_to(jid: int) -> list[int]:
        out: list[int] = []
        for a in list(model.supports[jid])[1:]:
            out.extend(t.per_pin[a])
        return out

    tree_paths, mimic_paths = [], [None] * len(t.mimics)
    for jid in range(1, model.njoints):
        full = path_to(jid)
        for k, i in enumerate(t.per_pin[jid]):
            path = tuple(full[:len(full) - len(t.per_pin[jid]) + k + 1])
            if i >= 0:
                tree_paths.append(path)
            else:
                mimic_paths[-i - 1] = path
    closures, loop_seqs, extra = _closure_loops(model, data, bodies, t, constraint_models, closure_names, where, path_to)
    tree_paths.extend(extra)

    for name_, y in zip([j.name for j in t.joints] + [mi[0] for mi in t.mimics], t.raw + [mi[2] for mi in t.mimics]):
        check_numbers(y, f"{where}: joint '{one_line(name_)}' screw")   # a nan/huge placement built in Python
    scale = max([1.0] + [float(np.max(np.abs(y))) for y in t.raw])
    screws, exact = _rounded(t.raw + [mi[2] for mi in t.mimics], exact, where, scale)
    joints = [Joint(j.name, j.type, s, j.bodies) for j, s in zip(t.joints, screws)]
    mimics = _mimic_joints(model, t, screws[len(t.raw):], where)
    loops = _loops(loop_seqs, mimics)
    names = [j.name for j in joints] + [m.name for m in mimics]
    dup = next((x for x in names if names.count(x) > 1), None)
    if dup is not None:
        raise ModelError(f"{where}: joint name '{dup}' occurs twice after expanding spherical joints")
    for a in actuated:
        if a not in model.names:
            raise ModelError(f"{where}: name_mot: '{a}' is not a joint of the model")
    lead = {mi.name: joints[mi.leader].name for mi in mimics}    # an actuated mimic is driven by its leader
    actuated = list(dict.fromkeys(lead.get(a, a) for a in actuated))
    mimic_map = tuple((mi[7], mimics[k].leader, mi[4], mi[5]) for k, mi in enumerate(t.mimics) if not mi[8])
    robot = RobotModel(model, tuple(closures), tuple(t.jmap), tuple(tree_paths), tuple(t.groups), source, geometry,
                       mimic_paths=tuple(mimic_paths), mimic_map=mimic_map)
    limits = tuple(t.limits) if any(l is not None for l in t.limits) else ()
    return Mechanism(name=name or model.name or "robot", joints=tuple(joints), loops=tuple(loops),
                     description=description, source=source, actuated=tuple(actuated), robot=robot,
                     mimics=tuple(mimics), limits=limits)


def _dyadic(v: float) -> sp.Rational | None:
    """``v`` as an exact rational when it is ``k / 2**m`` with ``m <= 12`` and ``|k| < 2**40``; else None."""
    if not math.isfinite(v):
        return None
    x = v * 4096.0
    if x != math.floor(x) or abs(x) >= 2.0 ** 52:
        return None
    return sp.Rational(int(x), 4096)


def _revolute_triples(model, per_pin: list[list[int]], raw: list[np.ndarray], jmap: list[JointMap]) -> list[tuple[int, ...]]:
    """Chains of three 1-DOF revolute Pinocchio joints forming a spherical joint.

    Joints ``a -> b -> c`` (``a`` the only parent of ``b``, ``b`` of ``c``, the
    two intermediate bodies carrying no other joint) whose axes at the
    reference are linearly independent and meet in one point: the URDF way
    of writing a ball joint (e.g. ``*_rev0``, ``*_rev1``, ``*_rev2``).
    """
    children: list[list[int]] = [[] for _ in range(model.njoints)]
    for j in range(1, model.njoints):
        children[model.parents[j]].append(j)

    def revolute(j: int) -> bool:
        return len(per_pin[j]) == 1 and per_pin[j][0] >= 0 and jmap[per_pin[j][0]].kind in ("revolute", "unbounded")

    out = []
    taken: set = set()
    for a in range(1, model.njoints):
        if a in taken or not revolute(a) or len(children[a]) != 1:
            continue
        b = children[a][0]
        if not revolute(b) or len(children[b]) != 1:
            continue
        c = children[b][0]
        if not revolute(c):
            continue
        idx = [per_pin[a][0], per_pin[b][0], per_pin[c][0]]
        Y = np.stack([raw[i] for i in idx])
        W = Y[:, :3]
        if np.linalg.svd(W, compute_uv=False)[-1] < 1e-6:
            continue
        # common point x with x cross w_k = v_k for all three axes
        from ..screws import skew
        A = np.concatenate([-skew(W[k]) for k in range(3)])
        x = np.linalg.lstsq(A, Y[:, 3:].ravel(), rcond=None)[0]
        if float(np.max(np.abs(A @ x - Y[:, 3:].ravel()))) > 1e-9 * max(1.0, float(np.max(np.abs(Y)))):
            continue
        out.append(tuple(idx))
        taken.update((a, b, c))
    return out


_CLOSURE_TYPES = {"PointAnchorConstraintModel": "3d", "FrameAnchorConstraintModel": "6d"}


def constraint_list(constraints: Any, where: str = "pin.Model") -> list:
    """The loop-closure constraints of what Pinocchio 4 hands out, as one flat list.

    Accepts a list of constraint models (``RigidConstraintModel``,
    ``PointAnchorConstraintModel``, ``FrameAnchorConstraintModel``, generic
    ``pin.ConstraintModel``), the ``(point anchors, frame anchors)`` pair of
    ``pin.buildModelAndConstraintsFromMJCF`` (any tuple of such lists), or the
    dict of ``pin.buildModelsAndConstraintsFromMJCF`` (its ``*anchor*`` lists;
    joint-limit and friction constraints are not loop closures and are left out).
    Generic ``pin.ConstraintModel`` wrappers are unwrapped (``extract()``).
    """
    if constraints is None:
        return []
    if hasattr(constraints, "joint1_id") or type(constraints).__name__ == "ConstraintModel":
        constraints = [constraints]             # one constraint model on its own
    if isinstance(constraints, dict):
        out = []
        for key, value in constraints.items():
            if "anchor" in str(key) or "rigid" in str(key):
                out.extend(constraint_list(list(value), where))
        return out
    out = []
    for c in list(constraints):
        if hasattr(c, "joint1_id") or type(c).__name__ == "ConstraintModel":
            out.append(c.extract() if type(c).__name__ == "ConstraintModel" else c)
        elif isinstance(c, (str, bytes)) or not hasattr(c, "__iter__"):
            raise ModelError(f"{where}: unsupported constraint model {type(c).__name__} "
                             "(expected RigidConstraintModel, PointAnchorConstraintModel, FrameAnchorConstraintModel)")
        else:
            out.extend(constraint_list(c, where))        # a list inside the pair / tuple
    return out


def _constraint_frames(cm, where: str, c: int):
    """``(kind, (joint1, placement1), (joint2, placement2))`` of a closure; refuses desired offsets."""
    pin = _pin()
    label = f"constraint {c + 1}" + (f" '{cm.name}'" if getattr(cm, "name", "") else "")
    if isinstance(cm, pin.RigidConstraintModel):
        if cm.type == pin.ContactType.CONTACT_3D:
            kind = "3d"
        elif cm.type == pin.ContactType.CONTACT_6D:
            kind = "6d"
        else:
            raise ModelError(f"{where}: {label}: unsupported contact type {cm.type}")
        desired = np.array(cm.desired_contact_placement.homogeneous)
        if float(np.max(np.abs(desired - np.eye(4)))) > 1e-12:
            raise UnsupportedError(f"{where}: {label}: desired_contact_placement is not the identity; a loop "
                                   "closure makes frames A and B coincide (move frame B by it instead)")
    else:
        cls = type(cm).__name__
        if cls not in _CLOSURE_TYPES:
            raise ModelError(f"{where}: {label}: unsupported constraint model {cls} (expected RigidConstraintModel, "
                             "PointAnchorConstraintModel, FrameAnchorConstraintModel)")
        kind = _CLOSURE_TYPES[cls]
        offset = np.asarray(getattr(cm, "desired_constraint_offset", np.zeros(1)), dtype=float)
        if offset.size and float(np.max(np.abs(offset))) > 1e-12:
            raise UnsupportedError(f"{where}: {label}: desired_constraint_offset is not zero; a loop closure makes "
                                   "frames A and B coincide (move frame B by it instead)")
    return (kind, (int(cm.joint1_id), _homog(cm.joint1_placement)), (int(cm.joint2_id), _homog(cm.joint2_placement)))


def actuated_names(actuated: Any, model, where: str = "pin.Model") -> list[str]:
    """Actuated joint names from names, or from Gepetto's ``ActuationModel`` (``mot_joints_names`` / ``mot_joints_ids``)."""
    if actuated is None:
        return []
    if isinstance(actuated, str):
        return [actuated]
    for attr in ("mot_joints_names",):
        if hasattr(actuated, attr):
            return [str(n) for n in getattr(actuated, attr)]
    for attr in ("mot_joints_ids", "idMotJoints"):
        if hasattr(actuated, attr):
            ids = [int(i) for i in getattr(actuated, attr)]
            if any(not 0 < i < model.njoints for i in ids):
                raise ModelError(f"{where}: ActuationModel names joint ids outside the model")
            return [model.names[i] for i in ids]
    try:
        names = list(actuated)
    except TypeError:
        raise ModelError(f"{where}: actuated: expected joint names or an ActuationModel, "
                         f"got {type(actuated).__name__}") from None
    if not all(isinstance(n, str) for n in names):
        raise ModelError(f"{where}: actuated: expected joint names")
    return names


def _without_root(model, root: int, placement):
    """Copy of ``model`` without joint ``root`` (a root joint), its body welded to the universe at ``placement``.

    Written out instead of ``pin.buildReducedModel``, which needs a frame per
    joint (hand-built models have none).
    """
    pin = _pin()
    new = pin.Model()
    new.name = model.name
    ids = {0: 0, root: 0}
    for jid in range(1, model.njoints):
        if jid == root:
            new.appendBodyToJoint(0, model.inertias[jid], placement)
            continue
        parent = model.parents[jid]
        M = placement * model.jointPlacements[jid] if parent == root else model.jointPlacements[jid]
        nid = new.addJoint(ids[parent], model.joints[jid], M, model.names[jid])
        new.appendBodyToJoint(nid, model.inertias[jid], pin.SE3.Identity())
        new.lowerPositionLimit[new.joints[nid].idx_q:new.joints[nid].idx_q + new.joints[nid].nq] = \
            model.lowerPositionLimit[model.joints[jid].idx_q:model.joints[jid].idx_q + model.joints[jid].nq]
        new.upperPositionLimit[new.joints[nid].idx_q:new.joints[nid].idx_q + new.joints[nid].nq] = \
            model.upperPositionLimit[model.joints[jid].idx_q:model.joints[jid].idx_q + model.joints[jid].nq]
        ids[jid] = nid
    for f in list(model.frames)[1:]:
        if f.type == pin.FrameType.JOINT and f.parentJoint == root:
            continue
        pj = ids[f.parentJoint]
        M = placement * f.placement if f.parentJoint == root else f.placement
        new.addFrame(pin.Frame(f.name, pj, 0, M, f.type, f.inertia), False)
    return new


def _fixed_base(model, constraints: list, fix_base: bool, where: str):
    """Fix a free-flyer root at its neutral placement (``fix_base``), re-attaching the constraints; else refuse it."""
    pin = _pin()
    roots = [j for j in range(1, model.njoints)
             if model.parents[j] == 0 and model.joints[j].shortname() == "JointModelFreeFlyer"]
    if not roots:
        return model, constraints
    jid = roots[0]
    if not fix_base:
        raise ModelError(f"{where}: joint '{model.names[jid]}' is a free-flyer root (floating, not a lower pair); "
                         "fix it at its placement with --fix-base (Python: fix_base=True)")
    q = pin.neutral(model)
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    reduced = _without_root(model, jid, data.oMi[jid])
    out = []
    for cm in constraints:
        ends = []
        for j, M in ((int(cm.joint1_id), cm.joint1_placement), (int(cm.joint2_id), cm.joint2_placement)):
            if j == jid:
                ends.append((0, data.oMi[jid] * M))
            else:
                ends.append((reduced.getJointId(model.names[j]), pin.SE3(M)))
        kind, _, _ = _constraint_frames(cm, where, len(out))
        ctype = pin.ContactType.CONTACT_3D if kind == "3d" else pin.ContactType.CONTACT_6D
        new = pin.RigidConstraintModel(ctype, reduced, ends[0][0], ends[0][1], ends[1][0], ends[1][1],
                                       pin.ReferenceFrame.LOCAL)
        new.name = getattr(cm, "name", "")
        out.append(new)
    return reduced, out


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


# --------------------------------------------------- chains of screw models

@dataclass(frozen=True, eq=False)
class ChainModel:
    """Pinocchio model of the open chains of a screw model (one serial chain per loop).

    Attributes
    ----------
    model : pin.Model
        Loop ``l`` is a chain from the universe whose ``k``-th joint has the
        world screw ``s_j Y_j`` at ``q = 0`` (joints shared by loops appear
        once per loop); its last joint carries frame ``end_frames[l]`` with
        world placement ``f_l(q)`` (SPEC 2, seed eq. fl).
    chains : tuple of tuple of int
        Pinocchio joint ids of each loop, in loop order.
    end_frames : tuple of int
        Frame ids of the loop ends.
    joints : tuple of tuple of int
        Mechanism joint index of each chain position.
    """

    model: Any
    chains: tuple[tuple[int, ...], ...]
    end_frames: tuple[int, ...]
    joints: tuple[tuple[int, ...], ...]

    def pin_configuration(self, q: Sequence[float]) -> np.ndarray:
        """Pinocchio configuration of mechanism joint values ``q``: ``q_j`` at every chain position of joint ``j``."""
        q = np.asarray(q, dtype=float)
        return np.array([q[j] for js in self.joints for j in js], dtype=float)

    def visual_model(self):
        """Screw models have no meshes: ``None`` (same interface as :meth:`RobotModel.visual_model`)."""
        return None


def _frame_of_screw(y: np.ndarray, where: str, name: str):
    """``(joint model, world placement)`` of a Pinocchio joint with world screw ``y`` at its reference."""
    pin = _pin()
    w, v = y[:3], y[3:]
    nw = float(np.linalg.norm(w))
    if nw < 1e-12:
        nv = float(np.linalg.norm(v))
        if nv < 1e-12:
            raise ModelError(f"{where}: joint '{name}' has a zero screw")
        e, p, jm = v / nv, np.zeros(3), pin.JointModelPZ()
        if abs(nv - 1) > 1e-9:
            raise UnsupportedError(f"{where}: joint '{name}': prismatic direction is not a unit vector")
    else:
        if abs(nw - 1) > 1e-9:
            raise UnsupportedError(f"{where}: joint '{name}': angular part is not a unit vector")
        e = w
        h = float(w @ v)
        p = np.cross(w, v)          # the point of the axis closest to the origin
        jm = pin.JointModelRZ() if abs(h) < 1e-14 else pin.JointModelHZ(h)
    # any rotation taking z to e
    z = np.array([0.0, 0.0, 1.0])
    a = np.cross(z, e)
    s, c = float(np.linalg.norm(a)), float(z @ e)
    R = np.eye(3) if s < 1e-15 and c > 0 else (np.diag([1.0, -1.0, -1.0]) if s < 1e-15 else _rot(a / s, math.atan2(s, c)))
    M = np.eye(4)
    M[:3, :3], M[:3, 3] = R, p
    return jm, M


def build_pinocchio_model(mech: Mechanism) -> ChainModel:
    """A ``pin.Model`` of the open chains of a screw model (one chain per loop; see :class:`ChainModel`).

    Parameters are replaced by their values.  Revolute, prismatic and helical
    screws with unit axes are supported.
    """
    pin = _pin()
    m = mech.substituted() if mech.parameters else mech
    where = mech.source or mech.name
    model = pin.Model()
    model.name = mech.name
    chains, ends, joints = [], [], []
    for l, loop in enumerate(m.loops):
        parent, parentM = 0, np.eye(4)
        ids = []
        Z = m.loop_screw_array(l)
        for k, j in enumerate(loop.joints):
            jm, M = _frame_of_screw(Z[k], where, m.joints[j].name)
            jid = model.addJoint(parent, jm, pin.SE3(inverse_transform(parentM) @ M), f"{loop.name}:{k + 1}:{m.joints[j].name}")
            model.appendBodyToJoint(jid, pin.Inertia.Identity(), pin.SE3.Identity())
            ids.append(jid)
            parent, parentM = jid, M
        C = np.eye(4) if loop.closure is None else np.asarray(loop.closure, dtype=float)
        fid = model.addFrame(pin.Frame(f"{loop.name}:end", parent, 0, pin.SE3(inverse_transform(parentM) @ C),
                                       pin.FrameType.OP_FRAME), False)
        chains.append(tuple(ids))
        ends.append(fid)
        joints.append(tuple(loop.joints))
    return ChainModel(model, tuple(chains), tuple(ends), tuple(joints))


# ------------------------------------------------------------------ check

@dataclass
class CheckResult:
    """Largest deviations between the POE engine and Pinocchio over the tested configurations.

    Attributes
    ----------
    samples : int
        Configurations tested.
    screw_deviation : float
        Largest entry of ``S_i(q)`` (engine) minus Pinocchio's world Jacobian column.
    residual_deviation : float
        Largest entry of the loop transform (engine) minus the one from Pinocchio's placements.
    scale : float
        Length scale (largest reference screw entry, at least 1); deviations are compared with ``tol * scale``.
    tol : float
    worst : str
        Where the largest deviation occurred.
    """

    model: str
    samples: int
    screw_deviation: float
    residual_deviation: float
    scale: float
    tol: float
    worst: str = ""
    mode: str = "robot"
    tree: tuple | None = None

    @property
    def ok(self) -> bool:
        return (max(self.screw_deviation, self.residual_deviation) <= self.tol * self.scale
                and not (self.tree and self.tree[1]))

    def to_json(self) -> dict:
        return {"model": self.model, "mode": self.mode, "samples": self.samples,
                "screw_deviation": self.screw_deviation, "residual_deviation": self.residual_deviation,
                "max_deviation": max(self.screw_deviation, self.residual_deviation),
                "scale": self.scale, "tol": self.tol, "ok": self.ok, "worst": self.worst,
                "urdf_tree": None if self.tree is None else {"joints": self.tree[0], "differences": list(self.tree[1])}}

    def text(self) -> str:
        status = "OK" if self.ok else "FAILED"
        out = (f"{one_line(self.model)}: {self.samples} configurations ({self.mode}), max screw deviation "
               f"{self.screw_deviation:.3g}, max loop residual deviation {self.residual_deviation:.3g} "
               f"(tolerance {self.tol:g} x scale {self.scale:.3g}): {status}"
               + (f"; worst at {one_line(self.worst)}" if self.worst and not self.ok else ""))
        if self.tree is not None:
            n, diffs = self.tree
            out += (f"\nURDF joint tree, second parse (yourdfpy) vs Pinocchio: {n} movable joints, "
                    + ("axes, origins, limits and mimic couplings agree" if not diffs else
                       f"{len(diffs)} difference(s):\n" + "\n".join(f"  {d}" for d in diffs)))
        return out


def _random_configurations(mech: Mechanism, samples: int, seed: int, scale: float) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    Y = mech.screw_array()
    out = []
    for _ in range(samples):
        q = rng.uniform(-math.pi, math.pi, mech.n)
        prism = np.linalg.norm(Y[:, :3], axis=1) < 1e-12
        q[prism] = rng.uniform(-0.5, 0.5, int(prism.sum())) * scale
        out.append(q)
    return out


def check(mech: Mechanism, samples: int = 20, seed: int = 0, q: Sequence[float] | None = None,
          tol: float | None = None) -> CheckResult:
    """Cross-check the engine's screws and loop transforms against Pinocchio (SPEC 2).

    At ``q`` (default ``mech.q0``) and at ``samples`` random configurations:

    * robots (``mech.robot``): the world screws ``S_i(q)`` along the tree and
      the engine's loop screws ``s_j S_j(q)`` (``Mechanism.loop_screws``,
      mapped to the world with ``Ad(P_A(q))``, ``P_A(q) = oMA(q) M_A0^-1`` from
      Pinocchio's placement of frame A) against the columns of
      ``pin.getJointJacobian(model, data, jid, WORLD)`` (rows swapped); the
      loop transform ``f_l(q)`` against ``M_A0 (oMA^-1 oMB) M_A0^-1`` from
      Pinocchio's frame placements (its translation only for ``3d`` closures);
    * screw models: the same on :func:`build_pinocchio_model`'s chains
      (loop screws against the chain's Jacobian columns, ``f_l(q)`` against
      the end frame's placement).

    Deviations are absolute; ``ok`` compares them with ``tol * scale`` (default
    ``tol`` 1e-9, scale the largest reference screw entry, at least 1).
    """
    pin = _pin()
    tol = 1e-9 if tol is None else float(tol)
    m = mech.substituted() if mech.parameters else mech
    Y = m.screw_array()
    scale = max(1.0, float(np.max(np.abs(Y))) if m.n else 1.0)
    qs = [m.configuration(q)] + _random_configurations(m, samples, seed, scale)
    worst = [0.0, 0.0, ""]

    def note(kind: int, dev: float, what: str) -> None:
        if dev > worst[kind]:
            worst[kind] = dev
            if dev >= max(worst[0], worst[1]):
                worst[2] = what

    if isinstance(m.robot, RobotModel):
        robot = m.robot
        model = robot.model
        data = model.createData()
        for s, qq in enumerate(qs):
            pq = robot.pin_configuration(qq)
            pin.computeJointJacobians(model, data, pq)
            pin.updateFramePlacements(model, data)
            Sw = world_screws(m, qq)
            pincol: dict[int, np.ndarray] = {}
            for i, jm in enumerate(robot.joint_map):
                if jm.kind == "closure":
                    continue
                J = np.array(pin.getJointJacobian(model, data, jm.pin_joint, pin.ReferenceFrame.WORLD)).reshape(6, -1)
                pincol[i] = _swap(J[:, model.joints[jm.pin_joint].idx_v + jm.index])
            # joints whose variables are not Pinocchio's (quaternion joints,
            # re-based triples): the same screw space in another basis
            span: dict[int, list[int]] = {}
            for g in robot.charts:
                for i in g:
                    span[i] = list(g)
            for i, jm in enumerate(robot.joint_map):
                if jm.kind == "spherical":
                    span[i] = [k for k, o in enumerate(robot.joint_map) if o.pin_joint == jm.pin_joint]
            mcols = _pin_mimic_columns(m, data)
            cols: dict[int, np.ndarray] = {}
            for i in pincol:
                if i in span:
                    B = np.stack([pincol[k] for k in span[i] if k in pincol], 1)
                    pcol = B @ np.linalg.lstsq(B, Sw[i], rcond=None)[0]
                else:
                    pcol = pincol[i]
                cols[i] = pcol
                note(0, float(np.max(np.abs(Sw[i] - pcol))), f"sample {s}, joint '{m.joints[i].name}'")
            for l, (loop, c) in enumerate(zip(m.loops, robot.closures)):
                oMA = _homog(data.oMi[c.joint1]) @ c.placement1
                oMB = _homog(data.oMi[c.joint2]) @ c.placement2
                PA = oMA @ inverse_transform(c.world_A0)
                LS = m.loop_screws(l, qq)
                for k, (j, sg) in enumerate(zip(loop.joints, loop.signs)):
                    mk = loop.mimic[k] if loop.mimic else -1
                    ref = cols.get(j, Sw[j]) if mk < 0 else float(m.mimics[mk].multiplier) * mcols[mk]
                    note(0, float(np.max(np.abs(sg * (Ad(PA) @ LS[k]) - ref))),
                         f"sample {s}, loop '{loop.name}', joint '{m.joints[j].name}'")
                f = m.loop_transform(l, qq)
                rel_pin = inverse_transform(oMA) @ oMB
                rel_ours = inverse_transform(c.world_A0) @ f @ c.world_A0
                if c.kind == "3d":
                    dev = float(np.max(np.abs(rel_ours[:3, 3] - rel_pin[:3, 3])))
                else:
                    dev = float(np.max(np.abs(rel_ours - rel_pin)))
                note(1, dev, f"sample {s}, loop '{loop.name}' residual")
        mode = "robot"
    else:
        chains = build_pinocchio_model(m)
        model = chains.model
        data = model.createData()
        for s, qq in enumerate(qs):
            pq = chains.pin_configuration(qq)
            pin.computeJointJacobians(model, data, pq)
            pin.updateFramePlacements(model, data)
            for l, loop in enumerate(m.loops):
                LS = m.loop_screws(l, qq)
                for k, jid in enumerate(chains.chains[l]):
                    J = np.array(pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)).reshape(6, -1)
                    pcol = _swap(J[:, model.joints[jid].idx_v])
                    note(0, float(np.max(np.abs(LS[k] - pcol))),
                         f"sample {s}, loop '{loop.name}', position {k + 1}")
                f = m.loop_transform(l, qq)
                note(1, float(np.max(np.abs(f - _homog(data.oMf[chains.end_frames[l]])))),
                     f"sample {s}, loop '{loop.name}' residual")
        mode = "screw chains"
    return CheckResult(mech.source or mech.name, len(qs), worst[0], worst[1], scale, tol, worst[2], mode)


def _pin_mimic_columns(mech: Mechanism, data) -> list[np.ndarray]:
    """Pinocchio's world screw of every mimic joint at the configuration of ``data`` (omega first).

    Mimic joints held as ordinary joints: their own Jacobian column; native
    ``JointModelMimic``: Pinocchio adds ``a S_m`` to the leader's column, so it
    is the leader's column in the mimic's Jacobian minus that in its parent's.
    """
    pin = _pin()
    robot = mech.robot
    model = robot.model
    out = []
    for k, mi in enumerate(mech.mimics):
        name = mi.name
        jid = model.getJointId(name)
        J = np.array(pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)).reshape(6, -1)
        if any(j == jid for j, _, _, _ in robot.mimic_map):
            out.append(_swap(J[:, model.joints[jid].idx_v]))
            continue
        leader = robot.joint_map[mi.leader].pin_joint
        col = model.joints[leader].idx_v
        par = model.parents[jid]
        Jp = np.array(pin.getJointJacobian(model, data, par, pin.ReferenceFrame.WORLD)).reshape(6, -1) if par \
            else np.zeros_like(J)
        out.append(_swap(J[:, col] - Jp[:, col]) / float(mi.multiplier))
    return out
