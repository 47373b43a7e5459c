"""Mimic joints (URDF ``<mimic>``, Pinocchio ``JointModelMimic``): a linear coupling x_m = a x_j.

References: the same linkage with the mimic joint written out as an independent joint (the
"hand-written" model, one more variable) — the chain rule says every differential of the coupled
loop along x is the extended loop's differential along (x, a x_j); Pinocchio's frame placements
(``check``); and the geometry of a square 4-bar (its motion has x4 = -x1).
"""
from __future__ import annotations

import os
import pickle
import textwrap

import numpy as np
import pytest
import sympy as sp

import pinlocal
from pinlocal.analysis import analyze
from pinlocal.expansion import evaluate, expand
from pinlocal.io.pinocchio import check
from pinlocal.mechanism import Joint, Loop, Mechanism, Mimic

from conftest import SHARED_CORPUS

SQUARE = [(0, 0), (1, 0), (1, 1), (0, 1)]


def _screw(p):
    x, y = p
    return (0, 0, 1, y, -x, 0)


def _square(multiplier):
    """Square 4-bar, joint 4 a mimic of joint 1 (leader and mimic in the same loop)."""
    joints = tuple(Joint(f"j{k + 1}", "revolute", tuple(sp.Integer(v) for v in _screw(p))) for k, p in enumerate(SQUARE[:3]))
    mim = Mimic("j4", "revolute", tuple(sp.Integer(v) for v in _screw(SQUARE[3])), 0, sp.nsimplify(multiplier))
    loop = Loop("L", (0, 1, 2, 0), (1, 1, 1, 1), None, (-1, -1, -1, 0))
    return Mechanism("square-mimic", joints, (loop,), mimics=(mim,))


def _square_written_out():
    joints = tuple(Joint(f"j{k + 1}", "revolute", tuple(sp.Integer(v) for v in _screw(p))) for k, p in enumerate(SQUARE))
    return Mechanism("square", joints, (Loop("L", (0, 1, 2, 3), (1, 1, 1, 1)),))


@pytest.mark.parametrize("a", [-1, 2, sp.Rational(1, 3)])
def test_differentials_follow_the_chain_rule(a):
    m, ext = _square(a), _square_written_out()
    X = np.random.default_rng(1).normal(size=(7, 3))
    Xe = np.column_stack([X, float(a) * X[:, 0]])          # x4 = a x1
    np.testing.assert_allclose(evaluate(m, X, 5), evaluate(ext, Xe, 5), atol=1e-12)
    # exact polynomials: substitute x4 = a x1 in the written-out model's Taylor terms
    e, ee = expand(m, 3, exact=True), expand(ext, 3, exact=True)
    x1, x4 = sp.symbols("x1 x4")
    for k in (1, 2, 3):
        for r in range(3):
            for c in range(4):
                got = sp.expand(e.ring.sympy(e.taylor_term(0, k)[r][c]))
                want = sp.expand(ee.ring.sympy(ee.taylor_term(0, k)[r][c]).subs(x4, a * x1))
                assert sp.simplify(got - want) == 0


def test_jacobian_and_loop_transform_of_a_mimic():
    m, ext = _square(-1), _square_written_out()
    q = np.array([0.3, -0.2, 0.1])
    qe = np.append(q, -q[0])
    E = np.zeros((4, 3))
    E[[0, 1, 2], [0, 1, 2]] = 1
    E[3, 0] = -1
    np.testing.assert_allclose(m.jacobian(q), ext.jacobian(qe) @ E, atol=1e-14)
    np.testing.assert_allclose(m.loop_transform(0, q), ext.loop_transform(0, qe), atol=1e-14)


def test_analysis_keeps_a_consistent_coupling_and_locks_an_inconsistent_one():
    # the square 4-bar moves with x = t (1, -1, 1, -1): x4 = -x1 keeps that motion, x4 = 2 x1 kills it
    keep = analyze(_square(-1))
    assert (keep.rank, keep.differential_dof, keep.local_dof, keep.type) == (2, 1, 1, "regular")
    lock = analyze(_square(2))
    assert (lock.rank, lock.differential_dof, lock.local_dof, lock.type) == (3, 0, 0, "isolated")


URDF = """<robot name="mimic_fourbar">
  <link name="ground"/><link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="revolute"><parent link="ground"/><child link="a"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 1 0"/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="ground"/><child link="d"/>
    <origin xyz="0 1 0"/><axis xyz="0 0 1"/>{limit}
    <mimic joint="j1" multiplier="{a}" offset="{b}"/></joint>
  <link name="d"/>
  <link name="endc"/><joint name="fc" type="fixed"><parent link="c"/><child link="endc"/><origin xyz="-1 0 0"/></joint>
  <link name="endd"/><joint name="fd" type="fixed"><parent link="d"/><child link="endd"/><origin xyz="0 0 0"/></joint>
</robot>
"""


def _urdf(tmp_path, a="-1", b="0", limit='<limit lower="-1" upper="1" effort="1" velocity="1"/>'):
    p = tmp_path / "robot.urdf"
    p.write_text(URDF.format(a=a, b=b, limit=limit))
    (tmp_path / "robot.yaml").write_text("closed_loop: [['endc', 'endd']]\ntype: ['6d']\nname_mot: ['j1']\n")
    return str(p)


def test_urdf_mimic_is_a_coupling_not_a_variable(tmp_path):
    m = pinlocal.load(_urdf(tmp_path))
    assert m.joint_names[:3] == ["j1", "j2", "j3"] and "j4" not in m.joint_names
    assert [(mi.name, m.joints[mi.leader].name, mi.multiplier) for mi in m.mimics] == [("j4", "j1", -1)]
    res = check(m, samples=6)
    assert res.ok, res.text()                       # Pinocchio's placements with q_j4 = -q_j1
    # the limits of the URDF are kept (j3 has none: URDF's 0/0 default), the mimic's own too
    assert m.limits[:3] == ((-1.0, 1.0), (-2.0, 2.0), None) and m.mimics[0].limits == (-1.0, 1.0)


@pytest.mark.parametrize("a", ["1", "-1"])
def test_urdf_mimic_analyses_like_the_hand_built_coupling(tmp_path, a):
    # the URDF traverses j1..j3 up from frame A and j4 down to frame B, so its x4 is the hand model's -x4:
    # <mimic multiplier=a> is the hand-built x4 = -a x1 (a = 1 keeps the parallelogram motion)
    m = pinlocal.load(_urdf(tmp_path, a=a))
    got, ref = analyze(m), analyze(_square(-int(a)))
    assert (got.rank, got.differential_dof, got.local_dof, got.type) == \
        (ref.rank, ref.differential_dof, ref.local_dof, ref.type)
    assert got.type == ("regular" if a == "1" else "isolated")


def test_urdf_mimic_offset_is_the_reference(tmp_path):
    m = pinlocal.load(_urdf(tmp_path, a="-1", b="0.25"))
    q = np.random.default_rng(0).uniform(-0.5, 0.5, m.n)
    pq = m.robot.pin_configuration(q)
    j4 = m.robot.model.joints[m.robot.model.getJointId("j4")].idx_q
    j1 = m.robot.model.joints[m.robot.model.getJointId("j1")].idx_q
    assert pq[j4] == pytest.approx(-pq[j1] + 0.25)
    assert check(m, samples=4).ok


def test_native_pinocchio_mimic_matches_the_urdf_path(tmp_path):
    import pinocchio as pin
    from pinlocal.io.pinocchio import from_pinocchio
    from pinlocal.io.urdf import load_urdf
    path = _urdf(tmp_path)
    ours = load_urdf(path)
    model = pin.buildModelFromUrdf(path)
    model = pin.transformJointIntoMimic(model, model.getJointId("j1"), model.getJointId("j4"), -1.0, 0.0)
    cms = ours.robot.constraint_models()
    # constraint placements refer to joint ids of the original tree: rebuild them on the mimic model
    native = from_pinocchio(model, [pin.RigidConstraintModel(c.type, model, c.joint1_id, c.joint1_placement,
                                                             c.joint2_id, c.joint2_placement,
                                                             pin.ReferenceFrame.LOCAL) for c in cms])
    assert native.joint_names == ours.joint_names and len(native.mimics) == 1
    np.testing.assert_allclose(native.screw_array(), ours.screw_array(), atol=1e-12)
    np.testing.assert_allclose(np.array(native.mimics[0].screw, dtype=float),
                               np.array(ours.mimics[0].screw, dtype=float), atol=1e-12)
    assert check(native, samples=4).ok


def test_mimic_models_pickle(tmp_path):
    m = pinlocal.load(_urdf(tmp_path))
    back = pickle.loads(pickle.dumps(m))
    assert back == m and back.mimics == m.mimics
    np.testing.assert_allclose(back.robot.pin_configuration([0.1, 0.2, 0.3, 0, 0, 0]),
                               m.robot.pin_configuration([0.1, 0.2, 0.3, 0, 0, 0]))


TALOS = os.path.join(SHARED_CORPUS, "true_talos_2_legs", "talos_full_v2.urdf")


@pytest.mark.skipif(not os.path.isfile(TALOS), reason="needs ../shared/corpus")
def test_true_talos_grippers_are_mimic_joints_and_it_assembles():
    from pinlocal.assembly import assemble
    m = pinlocal.load(TALOS)
    assert len(m.mimics) == 12                       # six coupled joints per gripper
    names = {mi.name for mi in m.mimics}
    assert "gripper_left_fingertip_1_joint" in names and "gripper_left_joint" in m.joint_names
    a = assemble(m, time_limit=30)
    assert a.closure_residual() < 1e-9
    assert check(a, samples=3).ok
    res = analyze(a)
    assert res.differential_dof == a.n - res.rank


def test_show_traces_a_mimic_linkage(tmp_path):
    from pinlocal.cli import main
    from pinlocal.motions import LoopClosure
    path = _urdf(tmp_path, a="1")
    out = tmp_path / "page.html"
    assert main(["show", path, "--html", str(out)]) == 0 and out.stat().st_size > 0
    # the motion shown keeps the coupling: Pinocchio's frames close along the traced parallelogram motion
    m = pinlocal.load(path)
    q = np.array([0.2, -0.2, 0.2])
    assert LoopClosure.at(m).residual(q).max() < 1e-12
    assert check(m, q=q, samples=0).ok
