"""Pinocchio models as mechanisms: :func:`from_pinocchio` (README: Robots).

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
  along the world axes, after which the closure is rigid (README: omega-first convention).
* other joints (free-flyer, planar, translation, ellipsoid, composite)
  are refused with one line naming the joint; mimic joints become
  ``Mechanism.mimics``.

The ``pin.Model`` stays reachable through ``mechanism.robot``, a
:class:`~pinlocal.io.pinocchio.robot.RobotModel`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
import sympy as sp

from ...errors import ModelError
from ...mechanism import Joint, Loop, Mechanism, Mimic
from ...screws import inverse_transform, skew
from ...tolerances import Tolerances
from ...validate import check_numbers, one_line
from .constraints import _constraint_frames, _fixed_base, actuated_names, constraint_list
from .robot import Closure, JointMap, RobotModel, _homog, _pin, native_mimic_screw, world_jacobian

__all__ = ["from_pinocchio"]

# Pinocchio joint short names by kind.  Helical joints (HX/HY/HZ,
# HelicalUnaligned) exist since Pinocchio 3.
_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_UNBOUNDED = {"JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}
_HELICAL = {"JointModelHX", "JointModelHY", "JointModelHZ", "JointModelHelicalUnaligned"}
_SPHERICAL = {"JointModelSpherical": "spherical", "JointModelSphericalZYX": "zyx",
              "JointModelUniversal": "universal"}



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
    t = _Tree(per_pin=[[] for _ in range(model.njoints)])
    for jid in range(1, model.njoints):
        spec = _mimic_spec(model, jid, mimic, where)
        J = world_jacobian(model, data, jid)
        parent_body, jname = bodies[model.parents[jid]], model.names[jid]
        if spec is not None:
            leader, a, b, native = spec
            if a == 0:
                raise ModelError(f"{where}: mimic joint '{jname}' has multiplier 0 (a fixed joint: write it so)")
            if native:
                Y = native_mimic_screw(model, data, jid, leader, a)
                kind, lim = "revolute", None
            else:
                kind, count = _classify(model, jid, where)
                if count != 1:
                    raise ModelError(f"{where}: mimic joint '{jname}' is not a 1-DOF joint")
                Y = J[:, model.joints[jid].idx_v]
                lim = _limit(model, jid) if kind != "unbounded" else None
            t.per_pin[jid].append(-(len(t.mimics) + 1))
            t.mimics.append((jname, _joint_type(kind, Y), Y, leader, a, b, (parent_body, bodies[jid]), jid, native, lim))
            continue
        kind, count = _classify(model, jid, where)
        iv = model.joints[jid].idx_v
        R = np.array(data.oMi[jid].rotation)
        used: set = set()
        for k in range(count):
            Y = J[:, iv + k]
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
            # frame after it starts with A's orientation (README: omega-first convention)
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


def _rounded(raw: Sequence[np.ndarray], exact: bool | None, where: str, scale: float,
             tols: Tolerances) -> tuple[list, bool]:
    """Screws as sympy entries: exact dyadic rationals when all are short binary fractions (or ``exact``).

    Entries below ``tols.snap * scale`` are floating noise of the rpy -> rotation conversion: zero.
    """
    snapped = [np.where(np.abs(y) < tols.snap * scale, 0.0, y) for y in raw]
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


def _tree_paths(model, t: _Tree) -> tuple[Callable[[int], list[int]], list, list]:
    """``path_to(pin joint)`` (mechanism entries from the root, chain order) and the paths of every joint / mimic.

    See :attr:`RobotModel.tree_paths` and :attr:`RobotModel.mimic_paths` (entries ``-(k+1)``: mimic ``k``).
    """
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
    return path_to, tree_paths, mimic_paths


def from_pinocchio(model, constraint_models: Sequence[Any] = (), name: str | None = None,
                   actuated: Sequence[str] | Any = (), source: str = "", description: str = "",
                   closure_names: Sequence[tuple[str, str]] | None = None,
                   geometry: Callable[[Any], Any] | None = None, exact: bool | None = None,
                   mimic: dict | None = None, fix_base: bool = False, tolerances: Tolerances | None = None) -> Mechanism:
    """Mechanism of a ``pin.Model`` with loop-closure constraints (README: Robots).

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
    tolerances : Tolerances, optional
        ``snap``, ``spherical_axes``, ``concurrent_axes`` (default :class:`Tolerances()`).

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
    tols = Tolerances.coerce(tolerances)
    t.groups.extend(g for g in _revolute_triples(model, t.per_pin, t.raw, t.jmap, tols)
                    if not any(t.joints[i].name in actuated for i in g))

    path_to, tree_paths, mimic_paths = _tree_paths(model, t)
    closures, loop_seqs, extra = _closure_loops(model, data, bodies, t, constraint_models, closure_names, where, path_to)
    tree_paths.extend(extra)

    for name_, y in zip([j.name for j in t.joints] + [mi[0] for mi in t.mimics], t.raw + [mi[2] for mi in t.mimics]):
        check_numbers(y, f"{where}: joint '{one_line(name_)}' screw")   # a nan/huge placement built in Python
    scale = max([1.0] + [float(np.max(np.abs(y))) for y in t.raw])
    screws, exact = _rounded(t.raw + [mi[2] for mi in t.mimics], exact, where, scale, tols)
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


def _revolute_triples(model, per_pin: list[list[int]], raw: list[np.ndarray], jmap: list[JointMap],
                      tols: Tolerances) -> list[tuple[int, ...]]:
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
        if np.linalg.svd(W, compute_uv=False)[-1] < tols.spherical_axes:
            continue
        # common point x with x cross w_k = v_k for all three axes
        A = np.concatenate([-skew(W[k]) for k in range(3)])
        x = np.linalg.lstsq(A, Y[:, 3:].ravel(), rcond=None)[0]
        if float(np.max(np.abs(A @ x - Y[:, 3:].ravel()))) > tols.concurrent_axes * max(1.0, float(np.max(np.abs(Y)))):
            continue
        out.append(tuple(idx))
        taken.update((a, b, c))
    return out
