"""Actuation outputs downstream of mimic joints: body paths and output Jacobians follow the couplings.

A body reached through a mimic joint ``x_m = a x_j`` moves with the factor ``exp(s a x_j hat(Y_m))``
(chain rule).  References, independent of the package's path code: finite differences of the output's
pose written out by hand (products of exponentials of the joints' screws at the joints' values, mimic
values substituted), for a robot Pinocchio's placements and Pinocchio's frame Jacobian with the
chain rule applied by hand (leader column + a * mimic column).
"""
from __future__ import annotations

import textwrap

import numpy as np
import pytest
import sympy as sp

import pinlocal
from pinlocal.actuation import actuation_analysis, output_jacobian, resolve_outputs, welded_linkage
from pinlocal.analysis import analyze
from pinlocal.bodies import body_motion, body_paths, body_twist_jacobian, rebased
from pinlocal.screws import exp_screw

RNG = np.random.default_rng(7)


def _twist_fd(pose, q, h=1e-6):
    """Spatial twists (omega first, world frame) per coordinate of ``pose(q)`` by central differences; (6, n)."""
    out = np.zeros((6, q.size))
    for i in range(q.size):
        e = np.zeros(q.size)
        e[i] = h
        dT = (pose(q + e) - pose(q - e)) / (2 * h)
        X = dT @ np.linalg.inv(pose(q))
        out[:, i] = [X[2, 1], X[0, 2], X[1, 0], *X[:3, 3]]
    return out


# ---------------------------------------------------------------- a TOML screw model with a gripper

GRIPPER_TOML = textwrap.dedent("""
    name = "parallelogram with a gripper"
    [[joint]]
    name = "1"
    axis = [0, 0, 1]
    point = [0, 0, 0]
    bodies = ["ground", "crank"]
    actuated = true
    [[joint]]
    name = "2"
    axis = [0, 0, 1]
    point = [1, 0, 0]
    bodies = ["crank", "coupler"]
    [[joint]]
    name = "3"
    axis = [0, 0, 1]
    point = [1, 1, 0]
    bodies = ["coupler", "rocker"]
    [[joint]]
    name = "4"
    axis = [0, 0, 1]
    point = [0, 1, 0]
    bodies = ["rocker", "ground"]
    mimic = { joint = "1", multiplier = -1 }      # x4 = -x1: the square's parallelogram motion
    [[joint]]
    name = "fl"
    axis = [1, 0, 0]
    point = [0, "1/2", "1/4"]
    bodies = ["rocker", "finger_l"]
    actuated = true
    [[joint]]
    name = "fr"
    axis = [0, 1, 0]
    point = ["1/3", 1, "1/4"]
    bodies = ["rocker", "finger_r"]
    mimic = { joint = "fl", multiplier = "-1/2", offset = 0.1 }
    """)

# reference screws by hand: revolute about axis w through point p is (w, p x w)
_AXES = {"1": ((0, 0, 1), (0, 0, 0)), "4": ((0, 0, 1), (0, 1, 0)), "fr": ((0, 1, 0), (1 / 3, 1, 1 / 4))}


def _hand_screw(name):
    w, p = (np.array(v, dtype=float) for v in _AXES[name])
    return np.concatenate([w, np.cross(p, w)])


def _finger_r_pose(x):
    """Pose of finger_r by hand: ground -> rocker across joint 4 against its sense, then fr (x = x1, x2, x3, xfl)."""
    x4, xfr = -x[0], -0.5 * x[3]
    return exp_screw(-_hand_screw("4"), x4) @ exp_screw(_hand_screw("fr"), xfr)


@pytest.fixture
def gripper(tmp_path):
    p = tmp_path / "gripper.toml"
    p.write_text(GRIPPER_TOML)
    return pinlocal.load(p)


def test_body_paths_cross_mimic_joints(gripper):
    paths = body_paths(gripper)
    # every body is reached, finger_r through two mimic joints (4, leader x1; fr, leader x_fl)
    assert set(paths) == {"ground", "crank", "coupler", "rocker", "finger_l", "finger_r"}
    p = paths["finger_r"]
    assert (p.joints, p.signs, p.mimic) == ((0, 3), (-1, 1), (0, 1))
    assert gripper.chain_reference_screws(p)[1] == tuple(sp.Rational(-1, 2) * e for e in gripper.mimics[1].screw)


def test_output_jacobian_downstream_of_mimics_matches_finite_differences(gripper):
    for q in [np.zeros(4), RNG.uniform(-0.6, 0.6, 4), RNG.uniform(-0.6, 0.6, 4)]:
        J = body_twist_jacobian(gripper, "finger_r", q)
        np.testing.assert_allclose(J, _twist_fd(_finger_r_pose, q), atol=1e-8)
        np.testing.assert_allclose(body_motion(gripper, "finger_r", q), _finger_r_pose(q), atol=1e-14)
        (out,) = resolve_outputs(gripper, ["finger_r"])
        np.testing.assert_allclose(output_jacobian(gripper, [out], q), J, atol=0)


def test_rebased_mimic_outside_the_loops_keeps_its_world_screw(gripper):
    # fr is in no loop: re-basing at q must still move its screw (the output twist depends on it)
    q = np.array([0.3, -0.3, 0.3, 0.2])             # on the parallelogram motion: x = t(1, -1, 1), x4 = -x1
    assert gripper.closure_residual(q) < 1e-12
    base = rebased(gripper, q)
    np.testing.assert_allclose(body_twist_jacobian(base, "finger_r"), body_twist_jacobian(gripper, "finger_r", q),
                               atol=1e-12)


def test_actuation_with_an_output_behind_mimic_joints(gripper):
    a = analyze(gripper)
    act = actuation_analysis(a, outputs=["finger_r"])
    # inputs 1 and fl drive both freedoms (parallelogram, finger): no passive motion, outputs not idle
    assert (act.at.passive, act.generic.idle) == (0, 0)
    assert not act.type_II
    # the welded linkage's weld loop is the finger's path, mimic positions included:
    # its Jacobian rows are the output twists
    w = welded_linkage(gripper, None, ["finger_r"])
    np.testing.assert_allclose(w.jacobian()[6:], body_twist_jacobian(gripper, "finger_r"), atol=0)


# ---------------------------------------------------------------- a URDF gripper with <mimic>

GRIPPER_URDF = """<robot name="mimic_gripper">
  <link name="ground"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <link name="fl_link"/><link name="fr_link"/>
  <joint name="j1" type="revolute"><parent link="ground"/><child link="a"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 1 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="ground"/><child link="d"/>
    <origin xyz="0 1 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
    <mimic joint="j1" multiplier="1" offset="0"/></joint>
  <joint name="fl" type="revolute"><parent link="d"/><child link="fl_link"/>
    <origin xyz="0.5 0 0.25" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="fr" type="revolute"><parent link="d"/><child link="fr_link"/>
    <origin xyz="0.3 0.1 0.25" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
    <mimic joint="fl" multiplier="-0.5" offset="0.1"/></joint>
  <link name="endc"/><joint name="fc" type="fixed"><parent link="c"/><child link="endc"/><origin xyz="-1 0 0"/></joint>
  <link name="endd"/><joint name="fd" type="fixed"><parent link="d"/><child link="endd"/><origin xyz="0 0 0"/></joint>
  <link name="tip_r"/><joint name="ft" type="fixed"><parent link="fr_link"/><child link="tip_r"/>
    <origin xyz="0.1 0.05 0.2"/></joint>
</robot>
"""


@pytest.fixture
def urdf_gripper(tmp_path):
    p = tmp_path / "robot.urdf"
    p.write_text(GRIPPER_URDF)
    (tmp_path / "robot.yaml").write_text("closed_loop: [['endc', 'endd']]\ntype: ['6d']\n"
                                         "name_mot: ['j1', 'fl']\noutputs: ['tip_r']\n")
    return pinlocal.load(str(p))


def _pin_frame_jacobian_chain_rule(mech, frame, q):
    """Pinocchio's WORLD frame Jacobian (linear first), swapped to omega first, chain rule applied by hand."""
    import pinocchio as pin
    model = mech.robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, mech.robot.pin_configuration(q))
    pin.updateFramePlacements(model, data)
    F = np.array(pin.getFrameJacobian(model, data, model.getFrameId(frame), pin.ReferenceFrame.WORLD))
    F = np.vstack([F[3:], F[:3]])
    col = {name: model.joints[model.getJointId(name)].idx_v for name in ("j1", "j2", "j3", "j4", "fl", "fr")}
    J = np.zeros((6, mech.n))
    for i, name in enumerate(mech.joint_names):
        J[:, i] = F[:, col[name]]
    J[:, mech.joint_index("j1")] += 1.0 * F[:, col["j4"]]          # <mimic joint="j1" multiplier="1">
    J[:, mech.joint_index("fl")] += -0.5 * F[:, col["fr"]]         # <mimic joint="fl" multiplier="-0.5">
    return J


def _pin_pose(mech, frame):
    import pinocchio as pin
    model = mech.robot.model
    data = model.createData()
    fid = model.getFrameId(frame)

    def pose(q):
        pin.framesForwardKinematics(model, data, mech.robot.pin_configuration(q))
        return np.array(data.oMf[fid].homogeneous)
    return pose


def test_urdf_output_behind_mimics_matches_pinocchio(urdf_gripper):
    m = urdf_gripper
    assert m.joint_names == ["j1", "j2", "j3", "fl"] and [mi.name for mi in m.mimics] == ["j4", "fr"]
    (out,) = resolve_outputs(m, None)              # the YAML's outputs: tip_r, behind j4 and fr
    assert out.name == "tip_r" and out.body == "fr_link"
    for q in [np.zeros(4), RNG.uniform(-0.6, 0.6, 4)]:
        J = output_jacobian(m, [out], q)
        np.testing.assert_allclose(J, _pin_frame_jacobian_chain_rule(m, "tip_r", q), atol=1e-12)
        np.testing.assert_allclose(J, _twist_fd(_pin_pose(m, "tip_r"), q), atol=1e-7)
        # the body graph (used for welded linkages) agrees with Pinocchio's tree
        np.testing.assert_allclose(body_twist_jacobian(m, out.body, q), J, atol=1e-12)


def test_urdf_actuation_with_the_mimic_output(urdf_gripper):
    from pinlocal.assembly import assemble
    m = assemble(urdf_gripper, time_limit=10)
    act = actuation_analysis(analyze(m))
    assert act.outputs == ("tip_r",) and not act.type_II
    assert (act.at.passive, act.generic.idle) == (0, 0)


def test_native_pinocchio_mimic_output_matches_the_urdf_path(urdf_gripper):
    import pinocchio as pin
    from pinlocal.io.frames import frame_body, frame_jacobian
    from pinlocal.io.pinocchio import from_pinocchio
    ours = urdf_gripper
    model = pin.buildModelFromUrdf(ours.source)
    model = pin.transformJointIntoMimic(model, model.getJointId("j1"), model.getJointId("j4"), 1.0, 0.0)
    model = pin.transformJointIntoMimic(model, model.getJointId("fl"), model.getJointId("fr"), -0.5, 0.1)
    native = from_pinocchio(model, [pin.RigidConstraintModel(c.type, model, c.joint1_id, c.joint1_placement,
                                                             c.joint2_id, c.joint2_placement, pin.ReferenceFrame.LOCAL)
                                    for c in ours.robot.constraint_models()])
    assert native.joint_names == ours.joint_names and [mi.name for mi in native.mimics] == ["j4", "fr"]
    q = RNG.uniform(-0.6, 0.6, 4)
    assert frame_body(native, "tip_r") == "fr_link"
    np.testing.assert_allclose(frame_jacobian(native, "tip_r", q), frame_jacobian(ours, "tip_r", q), atol=1e-12)
    np.testing.assert_allclose(body_twist_jacobian(native, "fr_link", q), frame_jacobian(ours, "tip_r", q), atol=1e-12)
