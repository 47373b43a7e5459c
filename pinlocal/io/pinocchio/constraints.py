"""Loop-closure constraints and actuation as Pinocchio 4 hands them out, and fixing a free-flyer base.

Used by the reader (:func:`pinlocal.io.pinocchio.from_pinocchio`) before the tree is read.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ...errors import ModelError, UnsupportedError
from .robot import _homog, _pin

__all__ = ["constraint_list", "actuated_names"]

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
