"""Output frames of robots: Pinocchio frame Jacobians in the mechanism's joint variables (README: omega-first convention; Robots).

``pin.getFrameJacobian(model, data, frame, pin.ReferenceFrame.WORLD)`` gives the spatial twist of
a frame's body, LINEAR first, as a function of Pinocchio's velocity vector.  :func:`frame_jacobian`
swaps it to omega first and maps its columns to the mechanism's joint variables:

* 1-DOF joints, ``JointModelSphericalZYX`` and universal joints: Pinocchio's velocity components are
  the time derivatives of the mechanism's variables, the column is copied;
* quaternion spherical joints and spherical triples re-based by :mod:`pinlocal.assembly` (their
  variables are a chart of SO(3) that is not Pinocchio's): the world screw ``S_i(q)`` of the mechanism
  joint is written in the joint's column block (``S_i = B c``, least squares) and the frame's block
  applied to ``c``;
* the spherical joints of ``3d`` closures carry no Pinocchio body: zero;
* a mimic joint held as an ordinary Pinocchio joint (URDF ``<mimic>``): its column times the
  multiplier is added to its leader's (chain rule).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import ModelError
from ..mechanism import Mechanism
from ..screws import from_pinocchio as _swap
from .pinocchio import RobotModel, _pin, world_screws

__all__ = ["frame_body", "frame_jacobian"]


def _robot(mech: Mechanism) -> RobotModel:
    if not isinstance(mech.robot, RobotModel):
        raise ModelError(f"{mech.source or mech.name}: frame outputs need a robot model (URDF, MJCF, Pinocchio)")
    return mech.robot


def frame_body(mech: Mechanism, frame: str) -> str:
    """Name (in ``Joint.bodies``) of the body carrying Pinocchio frame ``frame`` (a link, body or frame name)."""
    robot = _robot(mech)
    model = robot.model
    if not model.existFrame(frame):
        raise ModelError(f"{mech.source or mech.name}: --outputs: '{frame}' is not a link or frame of the model")
    jid = int(model.frames[model.getFrameId(frame)].parentJoint)
    if jid == 0:
        raise ModelError(f"{mech.source or mech.name}: --outputs: '{frame}' is fixed to the ground (it cannot move)")
    last = [i for i, jm in enumerate(robot.joint_map) if jm.pin_joint == jid and jm.kind != "closure"]
    if last:
        return mech.joints[last[-1]].bodies[1]
    # a frame carried by a mimic joint (URDF <mimic> or JointModelMimic): the mimic's moved body
    return next(mi.bodies[1] for mi in mech.mimics if mi.name == model.names[jid])


def frame_jacobian(mech: Mechanism, frame: str, q: Sequence[float] | None = None) -> np.ndarray:
    """Twist of frame ``frame``'s body (omega first, world frame) per joint rate; shape ``(6, n)``.

    Examples
    --------
    >>> import pinlocal
    >>> m = pinlocal.load(pinlocal.model_path("four_bar.urdf"))
    >>> frame_jacobian(m, "l2")[2].tolist()            # w_z: joints 1 and 2 turn link 2
    [1.0, 1.0, 0.0, 0.0]
    """
    pin = _pin()
    robot = _robot(mech)
    model = robot.model
    frame_body(mech, frame)                      # validates the name
    fid = model.getFrameId(frame)
    qv = mech.configuration(q)
    data = model.createData()
    Jall = pin.computeJointJacobians(model, data, robot.pin_configuration(qv))
    pin.updateFramePlacements(model, data)
    B = _swap(np.array(Jall).reshape(6, -1))          # column v: twist of Pinocchio velocity v, world
    F = _swap(np.array(pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.WORLD)).reshape(6, -1))
    col = robot.velocity_columns()
    groups = robot.chart_spans()
    S = world_screws(mech, qv) if groups else None
    out = np.zeros((6, mech.n))
    for i, c in enumerate(col):
        if c is None:
            continue
        if i not in groups:
            out[:, i] = F[:, c]
            continue
        cs = [col[k] for k in groups[i]]
        coef = np.linalg.lstsq(B[:, cs], S[i], rcond=None)[0]
        out[:, i] = F[:, cs] @ coef
    # mimic joints held as ordinary Pinocchio joints: their column enters the leader's with the multiplier
    # (chain rule); Pinocchio's own JointModelMimic shares its leader's velocity, already in that column
    for jid, leader, a, _ in robot.mimic_map:
        out[:, leader] += a * F[:, model.joints[jid].idx_v]
    return out
