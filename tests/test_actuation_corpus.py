"""Actuation of the corpus robots (Gepetto example-parallel-robots; skipped without ../shared).

Idle DOF (passive motions with the motors locked, at the assembled configuration): 5-bar 1 (the
coaxial closure joints let the closure body spin), delta 3 (three such spins), cassie 2 (the spins of
the two rods with spherical ends).  Type I / II configurations of the planar 5-bar and of the
"delta" (a planar 5-bar whose effector is kept parallel by two parallelograms) are CONSTRUCTED in
closed form (circle intersections in the plane of the joint axes, every body's rotation angle, joint
values = differences of body angles) and verified with Pinocchio alone: its constraint Jacobian
``pin.getConstraintsJacobian`` with the motor columns removed gains a kernel direction, along
which Pinocchio's frame Jacobian of the effector is non-zero.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

import pinlocal
from pinlocal.actuation import analyze
from pinlocal.assembly import assemble

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# ../shared beside the checkout (or beside its parent folder, for a git worktree under wt/)
CORPUS = next((c for c in (os.path.join(up, "shared", "corpus", "example-parallel-robots")
                           for up in (os.path.dirname(_ROOT), os.path.dirname(os.path.dirname(_ROOT))))
               if os.path.isdir(c)), "")
pytestmark = pytest.mark.skipif(not CORPUS, reason="corpus not available (../shared)")


def _robot(name):
    pytest.importorskip("pinocchio")
    # the constructions below assume the assembly mode reached from q = 0 when the URDF's joint limits are
    # not imposed (the delta's free2_rod1 limit +-pi/2 leads assembly to another mode of its parallelograms)
    from dataclasses import replace
    return assemble(replace(pinlocal.load(os.path.join(CORPUS, name, "robot.urdf")), limits=()))


@pytest.mark.parametrize("name,idle,outputs", [("5bar_linkage", 1, ["effector"]), ("robot_delta", 3, ["effector"]),
                                               ("cassie_like", 2, None)])
def test_corpus_idle_dof(name, idle, outputs):
    a = analyze(_robot(name), outputs=outputs)
    act = a.actuation
    assert act.inputs == tuple(a.mechanism.actuated)
    assert act.generic.passive == idle and act.at.passive == idle and not act.type_II
    assert act.locked.local_dof == idle and act.locked.type == "regular"
    if outputs:
        assert act.generic.idle == idle and act.type_I is False
    assert len(act.idle_joints) == idle


# ----------------------------------------------------------------------------- planar constructions

def _angle(v):
    return float(np.arctan2(v[1], v[0]))


def _cross(u, v):
    return float(u[0] * v[1] - u[1] * v[0])


def _circles(c1, r1, c2, r2, sign):
    d = float(np.linalg.norm(c2 - c1))
    a = (r1 ** 2 - r2 ** 2 + d ** 2) / (2 * d)
    h = np.sqrt(max(r1 ** 2 - a ** 2, 0.0))
    e = (c2 - c1) / d
    return c1 + a * e + sign * h * np.array([-e[1], e[0]])


class Planar:
    """A robot whose joint axes are all parallel to x: points in the (y, z) plane, body angles about +x."""

    def __init__(self, mech):
        import pinocchio as pin
        self.pin = pin
        self.m = mech
        self.model = mech.robot.model
        self.data = self.model.createData()
        self.q0 = np.array(mech.configuration(None))
        S = mech.screw_array()
        from pinlocal.bodies import world_screws_by_bodies
        W = world_screws_by_bodies(mech, self.q0)
        assert np.allclose(np.abs(W[:, 0]), 1) and np.allclose(W[:, 1:3], 0)
        self.sign = np.sign(W[:, 0])
        del S

    def point(self, frame, q=None):
        pin = self.pin
        pin.framesForwardKinematics(self.model, self.data, self.m.robot.pin_configuration(self.q0 if q is None else q))
        return np.array(self.data.oMf[self.model.getFrameId(frame)].translation)[1:]

    def configuration(self, body_rotation: dict) -> np.ndarray:
        """q0 + joint changes s_j (dtheta_B - dtheta_A) for body rotations dtheta (default 0)."""
        q = self.q0.copy()
        for j, jt in enumerate(self.m.joints):
            a, b = jt.bodies
            q[j] += self.sign[j] * (body_rotation.get(b, 0.0) - body_rotation.get(a, 0.0))
        return q

    def constrained_kernel(self, q, motors, frame):
        """Pinocchio only: (dim ker of the constraint Jacobian without motor columns, rank of the frame twist on it)."""
        pin = self.pin
        rb = self.m.robot
        cms = rb.constraint_models()
        cds = [c.createData() for c in cms]
        pq = rb.pin_configuration(q)
        pin.computeJointJacobians(self.model, self.data, pq)
        pin.updateFramePlacements(self.model, self.data)
        for c, d in zip(cms, cds):
            c.calc(self.model, self.data, d)
        Jc = np.array(pin.getConstraintsJacobian(self.model, self.data, cms, cds))
        keep = [self.model.joints[self.model.getJointId(j)].idx_v for j in self.model.names[1:] if j not in motors]
        s = np.linalg.svd(Jc[:, keep])[1]
        _, s, Vt = np.linalg.svd(Jc[:, keep])
        r = int(np.sum(s > 1e-9 * s[0]))
        N = Vt[r:].T
        F = np.array(pin.getFrameJacobian(self.model, self.data, self.model.getFrameId(frame),
                                          pin.ReferenceFrame.WORLD))[:, keep]
        sv = np.linalg.svd(F @ N, compute_uv=False) if N.shape[1] else np.zeros(0)
        return N.shape[1], int(np.sum(sv > 1e-9 * max(1.0, float(np.linalg.norm(F)))))


def _five_bar_type(kind):
    """The corpus 5-bar at a constructed type II (distal links aligned) or type I (leg 1 stretched) configuration."""
    P = Planar(_robot("5bar_linkage"))
    O1, A1, E, A2, O2 = (P.point(f) for f in ("mot1", "free1", "closedloop1_A", "free2", "mot2"))
    r1, r2, l1, l2 = (float(np.linalg.norm(v)) for v in (A1 - O1, A2 - O2, E - A1, E - A2))
    if kind == "II":
        A1n = A1
        A2n = _circles(A1n, l1 + l2, O2, r2, 1)
        En = A1n + l1 * (A2n - A1n) / np.linalg.norm(A2n - A1n)
    else:
        # leg 1 stretched (the effector sits on leg 2's distal link end_rod: with it fixed, crank 1 can turn)
        side = 1 if _cross(O2 - O1, E - O1) > 0 else -1       # keep the tip on its side of O1 O2
        En = _circles(O1, r1 + l1, O2, 0.8 * (r2 + l2), side)
        A1n = O1 + r1 * (En - O1) / np.linalg.norm(En - O1)
        A2n = _circles(O2, r2, En, l2, 1 if _cross(En - O2, A2 - O2) > 0 else -1)
    rot = {"rod": _angle(A1n - O1) - _angle(A1 - O1), "rod_3": _angle(A2n - O2) - _angle(A2 - O2),
           "rod_2": _angle(En - A1n) - _angle(E - A1), "end_rod": _angle(En - A2n) - _angle(E - A2)}
    return P, P.configuration(rot)


@pytest.mark.parametrize("kind", ["II", "I"])
def test_corpus_five_bar_constructed_singularities(kind):
    P, q = _five_bar_type(kind)
    m = P.m
    assert m.closure_residual(q) < 1e-12
    gen_dim, gen_rank = P.constrained_kernel(P.q0, ("mot1", "mot2"), "effector")
    dim, rank = P.constrained_kernel(q, ("mot1", "mot2"), "effector")
    assert (gen_dim, gen_rank) == (1, 0)            # the idle spin, the effector does not move
    act = analyze(m, q=q, outputs=["effector"]).actuation
    if kind == "II":
        assert (dim, rank) == (2, 1)                # Pinocchio: the effector moves with the motors locked
        assert act.type_II and not act.type_I and act.at.passive == 2 and act.generic.passive == 1
        assert act.locked.finite is False and act.locked.rigidity_order == 2
    else:
        assert (dim, rank) == (1, 0)
        assert act.type_I and not act.type_II
        assert act.welded.finite is False and act.welded.rigidity_order == 2


def test_corpus_delta_constructed_type_II_overlapping_rods():
    """Delta: main 5-bar O1 A1 P A2 O2 (cranks 0.04, connecting rods 0.06, |O1 O2| = 0.02); the
    transmission (4-bar on rod2) and the effector (4-bar on connecting_rod2) follow by circle intersections.
    The rods can only align folded (|A1 A2| = 0.12 is out of reach): A1 = A2, the two connecting rods
    overlap, and with the motors locked the effector swings about A1 = A2: a finite self-motion."""
    P = Planar(_robot("robot_delta"))
    O1, A1, E, A2, O2 = (P.point(f) for f in ("mot1_rod1", "free1_rod1", "free2_rod1", "free1_rod2", "mot1_rod2"))
    r1, r2, l1, l2 = (float(np.linalg.norm(v)) for v in (A1 - O1, A2 - O2, E - A1, E - A2))
    assert abs(l1 - l2) < 1e-12 and r1 + r2 + float(np.linalg.norm(O1 - O2)) < l1 + l2
    An = _circles(O1, r1, O2, r2, 1 if _cross(O2 - O1, A2 - O1) > 0 else -1)
    En = An + l2 * (E - A2) / np.linalg.norm(E - A2)
    # the transmission chain by circle intersections, each on the side it is on at q0 (any assembly mode)
    T1, T2, T3, E3 = (P.point(f) for f in ("free1_rod3", "free2_rod3", "free3_rod3", "closedloop3_A"))

    def follow(c1, c1n, x, c2, c2n):
        """New position of point x, rigidly at its distances from c1 and c2, given their new positions."""
        side = 1 if _cross(c2 - c1, x - c1) > 0 else -1
        return _circles(c1n, float(np.linalg.norm(x - c1)), c2n, float(np.linalg.norm(x - c2)), side)

    def rot2(t):
        return np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    T2n = follow(T1, T1, T2, A2, An)
    d_tr = _angle(An - T2n) - _angle(A2 - T2)
    T3n = T2n + rot2(d_tr) @ (T3 - T2)
    E3n = follow(T3, T3n, E3, E, En)
    rot = {"rod1": _angle(An - O1) - _angle(A1 - O1), "rod2": _angle(An - O2) - _angle(A2 - O2),
           "connecting_rod1": _angle(En - An) - _angle(E - A1), "connecting_rod2": _angle(En - An) - _angle(E - A2),
           "transmission_rod": _angle(T2n - T1) - _angle(T2 - T1), "transmission": d_tr,
           "transmission_connecting_rod": _angle(E3n - T3n) - _angle(E3 - T3),
           "effector": _angle(E3n - En) - _angle(E3 - E)}
    q = P.configuration(rot)
    m = P.m
    assert m.closure_residual(q) < 1e-12
    motors = ("mot1_rod1", "mot1_rod2")
    assert P.constrained_kernel(P.q0, motors, "effector") == (3, 0)
    assert P.constrained_kernel(q, motors, "effector") == (4, 1)
    act = analyze(m, q=q, outputs=["effector"]).actuation
    assert act.type_II and act.at.passive == 4 and act.generic.passive == 3 and act.generic.idle == 3
    assert act.locked.finite is True and act.locked.local_dof == 4
