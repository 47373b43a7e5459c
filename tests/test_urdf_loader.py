"""URDF + closure YAML loader (SPEC 4.2) on the project's own models and on models written here.

Independent references: the TOML screw models of the seed (same mechanisms, written by hand from
the seed's listing), hand-derived mobility of the RSSR / RUSR / RSS linkages (Chebychev-Gruebler-
Kutzbach with the idle coupler spin), and Pinocchio's own frame placements.
"""
from __future__ import annotations

import os
import textwrap

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

import pinlocal
from pinlocal.expansion import expand
from pinlocal.io.pinocchio import RobotModel, check
from pinlocal.io.urdf import load_urdf
from pinlocal.rings import fmpq_mpoly_to_sympy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = os.path.join(ROOT, "models")


def _rank(m, q=None, tol=1e-9):
    s = np.linalg.svd(m.jacobian(q), compute_uv=False)
    return int(np.sum(s > tol * s[0]))


@pytest.mark.parametrize("name", ["four_bar", "double_watt"])
def test_seed_models_as_urdf_have_the_toml_screws_and_loops(name):
    u = pinlocal.load(os.path.join(MODELS, name + ".urdf"))
    t = pinlocal.load(os.path.join(MODELS, name + ".toml")).substituted()
    assert sorted(u.joint_names, key=int) == sorted(t.joint_names, key=int)
    assert u.exact and t.exact                    # dyadic URDF numbers are read exactly
    for j in t.joints:
        assert tuple(u.joints[u.joint_index(j.name)].screw) == tuple(sp.Rational(x) for x in j.screw)
    # same fundamental cycles, by joint name and traversal sign, closure offset identity
    for lu, lt in zip(u.loops, t.loops):
        assert [u.joint_names[j] for j in lu.joints] == [t.joint_names[j] for j in lt.joints]
        assert lu.signs == lt.signs
        assert np.allclose(np.array(lu.closure, dtype=float), np.eye(4))
    assert u.closure_residual() == 0.0
    assert u.actuated == ("1",)


@pytest.mark.parametrize("name", ["four_bar", "double_watt"])
def test_seed_models_as_urdf_have_the_toml_expansions(name):
    """The engine's Taylor terms agree term by term after renaming the variables (joint order differs)."""
    u = pinlocal.load(os.path.join(MODELS, name + ".urdf"))
    t = pinlocal.load(os.path.join(MODELS, name + ".toml")).substituted()
    eu, et = expand(u, 3), expand(t, 3)
    xs_u = sp.symbols(f"x1:{u.n + 1}")
    xs_t = sp.symbols(f"x1:{t.n + 1}")
    perm = {xs_u[i]: xs_t[t.joint_index(nm)] for i, nm in enumerate(u.joint_names)}
    for l in range(t.gamma):
        for k in (1, 2, 3):
            Tu = sp.Matrix([[fmpq_mpoly_to_sympy(e, xs_u).xreplace(perm) for e in row]
                            for row in eu.taylor_term(l, k)])
            Tt = sp.Matrix([[fmpq_mpoly_to_sympy(e, xs_t) for e in row] for row in et.taylor_term(l, k)])
            assert sp.expand(Tu - Tt) == sp.zeros(3, 4)
            assert Tt != sp.zeros(3, 4) or k > 1


def test_seed_models_as_urdf_have_the_toml_analysis():
    analysis = pytest.importorskip("pinlocal.analysis")
    for name in ("four_bar", "double_watt"):
        u = pinlocal.load(os.path.join(MODELS, name + ".urdf"))
        t = pinlocal.load(os.path.join(MODELS, name + ".toml"))
        ru, rt = analysis.analyze(u), analysis.analyze(t)
        from pinlocal.report import analysis_json
        ju, jt = analysis_json(ru), analysis_json(rt)
        for key in ("rank", "max_rank", "differential_dof", "local_dof", "type", "singularity"):
            assert ju[key] == jt[key], (name, key)


def test_rssr_spherical_substitution_and_3d_closure():
    m = pinlocal.load(os.path.join(MODELS, "rssr.urdf"))
    # SPHERICAL -> ZYX revolute triple in place, 3d closure -> sphere at the end
    assert m.joint_names[:5] == ["crank", "ball_rz", "ball_ry", "ball_rx", "rocker"]
    assert [n.rsplit("_", 1)[1] for n in m.joint_names[5:]] == ["sx", "sy", "sz"]
    assert m.closure_residual() < 1e-15
    Y = m.screw_array()
    # the ball's axes meet at P = (1, 0, 0), the closure sphere's at Q = (1, 2, 1) (hand geometry)
    for rows, p in (([1, 2, 3], [1, 0, 0]), ([5, 6, 7], [1, 2, 1])):
        for i in rows:
            assert np.allclose(Y[i, 3:], np.cross(p, Y[i, :3]))
        assert abs(np.linalg.det(Y[rows, :3])) == pytest.approx(1.0)
    # RSSR: 8 joints, mobility 2 (crank + idle coupler spin) -> rank 6
    assert (m.n, m.gamma, _rank(m)) == (8, 1, 6)
    assert isinstance(m.robot, RobotModel) and m.robot.spherical_groups == ((1, 2, 3), (5, 6, 7))
    assert check(m, samples=5).ok


def _variant(tmp_path, yaml_text, urdf_name="rssr.urdf"):
    src = open(os.path.join(MODELS, urdf_name)).read()
    u = tmp_path / "robot.urdf"
    u.write_text(src)
    (tmp_path / "robot.yaml").write_text(textwrap.dedent(yaml_text))
    return str(u)


def test_ujoint_and_fixed_substitutions(tmp_path):
    # RUSR: the universal joint removes the coupler spin -> 7 joints, rank 6, 1 DOF
    p = _variant(tmp_path, """\
        closed_loop: [['coupler_Q', 'rocker_Q']]
        type: ['3d']
        name_mot: ['crank']
        joint_name: ['ball']
        joint_type: ['UJOINT_XY']
        """)
    m = load_urdf(p)
    assert m.joint_names[1:3] == ["ball_rx", "ball_ry"]
    assert (m.n, _rank(m)) == (7, 6)
    assert check(m, samples=4).ok
    # rocker FIXED: R-S-S with the end point fixed: crank locked, coupler spin free -> 7 joints, rank 6
    (tmp_path / "robot.yaml").write_text(textwrap.dedent("""\
        closed_loop: [['coupler_Q', 'rocker_Q']]
        type: ['3d']
        name_mot: []
        joint_name: ['ball', 'rocker']
        joint_type: ['SPHERICAL', 'FIXED']
        """))
    m = load_urdf(p)
    assert "rocker" not in m.joint_names and m.n == 7 and _rank(m) == 6
    assert check(m, samples=4).ok


def test_sidecar_defaults_and_closures_option(tmp_path):
    p = _variant(tmp_path, "closed_loop: [['coupler_Q', 'rocker_Q']]\ntype: ['3d']\n")
    m = pinlocal.load(p)                      # robot.yaml beside robot.urdf
    assert m.n == 6 and m.actuated == ()      # no substitution: ball is a revolute joint
    other = tmp_path / "other.yaml"
    other.write_text("closed_loop: [['coupler_Q', 'rocker_Q']]\ntype: ['6d']\n")
    m6 = pinlocal.load(p, closures=str(other))
    assert m6.n == 3 and m6.loops[0].name == "coupler_Q-rocker_Q"


def test_continuous_joint_and_pinocchio_configuration():
    """Joint 4 of four_bar.urdf is continuous (Pinocchio: cos, sin); the map to Pinocchio's q and
    the frame placements agree with the loop transform at random configurations."""
    m = pinlocal.load(os.path.join(MODELS, "four_bar.urdf"))
    robot = m.robot
    assert robot.model.joints[4].shortname() == "JointModelRUBZ"
    rng = np.random.default_rng(3)
    data = robot.model.createData()
    for _ in range(5):
        q = rng.uniform(-3, 3, 4)
        pq = robot.pin_configuration(q)
        assert pq.shape == (5,) and np.allclose(pq[3:5], [np.cos(q[3]), np.sin(q[3])])
        pin.framesForwardKinematics(robot.model, data, pq)
        oA = data.oMf[robot.model.getFrameId("closedloop1_A")].homogeneous
        oB = data.oMf[robot.model.getFrameId("closedloop1_B")].homogeneous
        # f_l = M_A0 (oMA^-1 oMB) M_A0^-1 with M_A0 = I here
        assert np.allclose(m.loop_transform(0, q), np.linalg.inv(oA) @ oB, atol=1e-12)


def test_visual_model_has_the_meshes_when_available():
    m = pinlocal.load(os.path.join(MODELS, "four_bar.urdf"))
    vis = m.robot.visual_model()
    assert vis is not None and vis.ngeoms == 0      # the test model has no geometry


SLIDER_CRANK = """<robot name="slider_crank">
  <link name="ground"/><link name="crank"/><link name="rod"/><link name="block"/><link name="slider"/>
  <link name="end"/>
  <joint name="r1" type="revolute"><parent link="ground"/><child link="crank"/><origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="r2" type="revolute"><parent link="crank"/><child link="rod"/><origin xyz="1 1 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="r3" type="revolute"><parent link="rod"/><child link="block"/><origin xyz="2 -1 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="p" type="prismatic"><parent link="ground"/><child link="slider"/><origin xyz="3 0 0" rpy="0 0 1.5707963267948966"/>
    <axis xyz="0 -1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="e" type="fixed"><parent link="slider"/><child link="end"/><origin xyz="0 0 0" rpy="0 0 -1.5707963267948966"/></joint>
</robot>
"""


def test_prismatic_urdf_joint(tmp_path):
    """Slider-crank: crank (0,0)-(1,1), rod to (3,0), slider along x (an rpy-rotated frame with axis
    -y: world direction +x).  Planar loop R R R P: rank 3, one DOF; screws by hand."""
    (tmp_path / "robot.urdf").write_text(SLIDER_CRANK)
    (tmp_path / "robot.yaml").write_text("closed_loop: [['block', 'end']]\ntype: ['6d']\nname_mot: ['r1']\n")
    m = pinlocal.load(str(tmp_path / "robot.urdf"))
    order = [m.joint_index(n) for n in ("r1", "r2", "r3", "p")]
    assert [m.joints[i].type for i in order] == ["revolute"] * 3 + ["prismatic"]
    Y = m.screw_array()[order]
    expect = [[0, 0, 1, 0, 0, 0], [0, 0, 1, 1, -1, 0], [0, 0, 1, 0, -3, 0], [0, 0, 0, 1, 0, 0]]
    assert np.allclose(Y, expect, atol=1e-12)
    assert m.exact              # cos(pi/2) = 6e-17 is rounding noise (snapped to 0): exact screws
    assert m.closure_residual() < 1e-12
    assert _rank(m) == 3
    assert check(m, samples=4).ok
