"""The Pinocchio cross-check (README: omega-first convention): the engine's screws and loop transforms against Pinocchio's.

Verification, not I/O; it lives beside the reader because it needs exactly what the reader builds
(the :class:`~pinlocal.io.pinocchio.robot.RobotModel` behind a robot, or the chains of
:func:`~pinlocal.io.pinocchio.export.build_pinocchio_model` for a screw model) and the same
optional dependency (``pin``), and nothing in the engine depends on it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ...mechanism import Mechanism
from ...screws import Ad, inverse_transform
from ...validate import one_line
from .export import build_pinocchio_model
from .robot import RobotModel, _homog, _pin, native_mimic_screw, world_jacobian, world_screws

__all__ = ["CheckResult", "check"]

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
    """Cross-check the engine's screws and loop transforms against Pinocchio (README: omega-first convention).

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
        _check_robot(m, qs, note)
        mode = "robot"
    else:
        _check_chains(m, qs, note)
        mode = "screw chains"
    return CheckResult(mech.source or mech.name, len(qs), worst[0], worst[1], scale, tol, worst[2], mode)


def _kinematics(model, data, pq: np.ndarray) -> None:
    """Pinocchio's joint Jacobians and frame placements at its configuration ``pq`` (into ``data``)."""
    pin = _pin()
    pin.computeJointJacobians(model, data, pq)
    pin.updateFramePlacements(model, data)


def _check_robot(m: Mechanism, qs: Sequence[np.ndarray], note: Callable[[int, float, str], None]) -> None:
    """:func:`check` for a robot: world screws, loop screws and loop transforms against its ``pin.Model``."""
    robot = m.robot
    model = robot.model
    data = model.createData()
    for s, qq in enumerate(qs):
        _kinematics(model, data, robot.pin_configuration(qq))
        Sw = world_screws(m, qq)
        pincol: dict[int, np.ndarray] = {}
        for i, (jm, c) in enumerate(zip(robot.joint_map, robot.velocity_columns())):
            if c is not None:
                pincol[i] = world_jacobian(model, data, jm.pin_joint)[:, c]
        span = robot.chart_spans()      # joints whose variables are not Pinocchio's: same screws, other basis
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


def _check_chains(m: Mechanism, qs: Sequence[np.ndarray], note: Callable[[int, float, str], None]) -> None:
    """:func:`check` for a screw model: loop screws and transforms against :func:`build_pinocchio_model`'s chains."""
    chains = build_pinocchio_model(m)
    model = chains.model
    data = model.createData()
    for s, qq in enumerate(qs):
        _kinematics(model, data, chains.pin_configuration(qq))
        for l, loop in enumerate(m.loops):
            LS = m.loop_screws(l, qq)
            for k, jid in enumerate(chains.chains[l]):
                pcol = world_jacobian(model, data, jid)[:, model.joints[jid].idx_v]
                note(0, float(np.max(np.abs(LS[k] - pcol))),
                     f"sample {s}, loop '{loop.name}', position {k + 1}")
            f = m.loop_transform(l, qq)
            note(1, float(np.max(np.abs(f - _homog(data.oMf[chains.end_frames[l]])))),
                 f"sample {s}, loop '{loop.name}' residual")


def _pin_mimic_columns(mech: Mechanism, data) -> list[np.ndarray]:
    """Pinocchio's world screw of every mimic joint at the configuration of ``data`` (omega first).

    Mimic joints held as ordinary joints: their own Jacobian column; native
    ``JointModelMimic``: Pinocchio adds ``a S_m`` to the leader's column, so it
    is the leader's column in the mimic's Jacobian minus that in its parent's.
    """
    robot = mech.robot
    model = robot.model
    out = []
    for mi in mech.mimics:
        jid = model.getJointId(mi.name)
        if any(j == jid for j, _, _, _ in robot.mimic_map):
            out.append(world_jacobian(model, data, jid)[:, model.joints[jid].idx_v])
        else:
            out.append(native_mimic_screw(model, data, jid, robot.joint_map[mi.leader].pin_joint, float(mi.multiplier)))
    return out
