"""MJCF through Pinocchio's parser: weld = 6d, connect = 3d closures, ball and slide joints.

References: the Bennett linkage's closed-form motion (tan(t1/2) tan(t2/2) = sin((b+a)/2)/sin((b-a)/2),
t3 = -t1, t4 = -t2), hand-derived mobility, Pinocchio's placements through ``check``.
"""
from __future__ import annotations

import math
import os

import numpy as np

import pinlocal
from pinlocal.io.pinocchio import check

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = os.path.join(ROOT, "models")


def _rank(m, q=None, tol=1e-9):
    s = np.linalg.svd(m.jacobian(q), compute_uv=False)
    return int(np.sum(s > tol * s[0]))


def test_bennett_mjcf_weld():
    m = pinlocal.load(os.path.join(MODELS, "bennett_mjcf.xml"))
    assert (m.n, m.gamma, m.joint_names) == (4, 1, ["1", "2", "3", "4"])
    assert m.loops[0].name == "closure"            # the <weld> name, kept in file order
    assert m.closure_residual() < 1e-13
    assert _rank(m) == 3                           # a 4R loop with one DOF
    assert check(m, samples=5).ok
    # Bennett's one-parameter motion closes the model's loop (model angles = theta - theta0)
    alpha, beta = math.pi / 3, math.pi / 2
    k = math.sin((beta + alpha) / 2) / math.sin((beta - alpha) / 2)
    th0 = np.array([0.7, 2.9465947179464975, -0.7, 3.336590589233089])
    assert math.tan(th0[0] / 2) * math.tan(th0[1] / 2) == __import__("pytest").approx(k)
    for dt in (0.05, -0.2, 0.6):
        t1 = th0[0] + dt
        t2 = 2 * math.atan(k / math.tan(t1 / 2))
        q = np.array([t1, t2, -t1, -t2]) - th0
        q[3] = (q[3] + math.pi) % (2 * math.pi) - math.pi
        assert m.closure_residual(q) < 1e-12
        assert _rank(m, q) == 3


FOURBAR_CONNECT = """<mujoco model="rrr_connect">
  <worldbody>
    <body name="base">
      <body name="crank">
        <joint name="j1" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.05"/>
        <body name="coupler" pos="1 0 0">
          <joint name="j2" type="hinge" axis="0 0 1"/>
          <geom type="capsule" fromto="0 0 0 0 1 0" size="0.05"/>
          <body name="rocker" pos="0 1 0">
            <joint name="j3" type="hinge" axis="0 0 1"/>
            <geom type="capsule" fromto="0 0 0 -1 0 0" size="0.05"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="pin_end" body1="rocker" anchor="-1 0 0"/>
  </equality>
</mujoco>
"""


def test_connect_is_a_3d_closure(tmp_path):
    """Planar 3R whose end point is pinned to the world: a 4-bar (1 DOF) with a spherical joint
    at the pin: 3 + 3 joints, one DOF -> rank 5."""
    p = tmp_path / "rrr.xml"
    p.write_text(FOURBAR_CONNECT)
    m = pinlocal.load(str(p))
    assert m.joint_names[:3] == ["j1", "j2", "j3"] and m.n == 6
    assert m.loops[0].name == "pin_end"
    assert m.closure_residual() < 1e-15
    assert _rank(m) == 5
    assert check(m, samples=4).ok


BALL_SLIDE = """<mujoco model="ball_slide">
  <worldbody>
    <body name="base">
      <body name="a">
        <joint name="hinge" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.05"/>
        <body name="b" pos="1 0 0">
          <joint name="ball" type="ball"/>
          <geom type="capsule" fromto="0 0 0 0 1 0" size="0.05"/>
          <body name="tip" pos="0 1 0"/>
        </body>
      </body>
      <body name="c" pos="1 1 0">
        <joint name="slide" type="slide" axis="1 0 0"/>
        <geom type="sphere" size="0.05"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <weld name="w" body1="b" body2="c"/>
  </equality>
</mujoco>
"""


def test_ball_and_slide_joints(tmp_path):
    p = tmp_path / "bs.xml"
    p.write_text(BALL_SLIDE)
    m = pinlocal.load(str(p))
    assert m.joint_names == ["hinge", "ball_rx", "ball_ry", "ball_rz", "slide"]
    assert [j.type for j in m.joints] == ["revolute"] * 4 + ["prismatic"]
    assert m.robot.model.joints[2].shortname() == "JointModelSpherical"
    assert m.closure_residual() < 1e-15
    # the weld makes b move with the slider: hinge + ball + slide (5) with rank 5 -> rigid
    assert _rank(m) == 5
    assert check(m, samples=5).ok


def test_new_constraint_api(tmp_path):
    """Pinocchio 4's PointAnchor/FrameAnchor constraint models are accepted like RigidConstraintModel."""
    import pinocchio as pin
    from pinlocal.io.pinocchio import from_pinocchio
    p = tmp_path / "rrr.xml"
    p.write_text(FOURBAR_CONNECT)
    model, points, frames = pin.buildModelAndConstraintsFromMJCF(str(p))[:3]
    assert len(points) == 1 and len(frames) == 0
    m = from_pinocchio(model, list(points) + list(frames))
    legacy = pinlocal.load(str(p))
    assert m.n == legacy.n == 6
    assert np.allclose(m.screw_array(), legacy.screw_array())
    assert np.allclose(np.array(m.loops[0].closure, dtype=float), np.array(legacy.loops[0].closure, dtype=float))
    assert check(m, samples=3).ok
    model_b, _, welds = pin.buildModelAndConstraintsFromMJCF(os.path.join(MODELS, "bennett_mjcf.xml"))[:3]
    w = from_pinocchio(model_b, list(welds))       # FrameAnchorConstraintModel: 6d
    assert w.n == 4 and _rank(w) == 3 and check(w, samples=3).ok
