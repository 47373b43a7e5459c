"""Screw models to Pinocchio: a ``pin.Model`` of the open chains of a mechanism (one serial chain per loop).

So that :func:`pinlocal.io.pinocchio.check` works for every model, also those without a URDF.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ...errors import ModelError, UnsupportedError
from ...mechanism import Mechanism
from ...screws import inverse_transform
from .robot import RobotModel, _pin, _rot

__all__ = ["ChainModel", "build_pinocchio_model", "pinocchio_model"]

def pinocchio_model(mechanism: Mechanism):
    """The ``pin.Model`` behind a robot mechanism, or one built from the screws (:func:`build_pinocchio_model`)."""
    if isinstance(mechanism.robot, RobotModel):
        return mechanism.robot.model
    return build_pinocchio_model(mechanism).model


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
        world placement ``f_l(q)`` (README: omega-first convention, seed eq. fl).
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
