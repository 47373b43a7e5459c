"""Assembly by damped least squares, the gimbal guard for spherical triples, and --at.

Closure is verified with Pinocchio's frame placements (independent forward kinematics), not only
with the residual the solver minimises.
"""
from __future__ import annotations

import os
import textwrap

import numpy as np
import pinocchio as pin
import pytest

import pinlocal
from pinlocal.assembly import assemble, gimbal_margins, rebase_triple
from pinlocal.cli import main
from pinlocal.errors import NotClosedError
from pinlocal.expansion import expand
from pinlocal.io.pinocchio import check

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = os.path.join(ROOT, "models")
from conftest import SHARED_CORPUS as CORPUS  # noqa: E402


def _rank(m, q=None, tol=1e-9):
    s = np.linalg.svd(m.jacobian(q), compute_uv=False)
    return int(np.sum(s > tol * s[0]))


def _pin_closure_error(m, q=None):
    """Largest mismatch of the closure frames in Pinocchio at the mechanism's configuration."""
    robot = m.robot
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.pin_configuration(m.configuration(q)))
    err = 0.0
    for c in robot.closures:
        oA = data.oMi[c.joint1].homogeneous @ c.placement1
        oB = data.oMi[c.joint2].homogeneous @ c.placement2
        d = oA - oB if c.kind == "6d" else (oA - oB)[:3, 3]
        err = max(err, float(np.max(np.abs(d))))
    return err


def test_assemble_from_open_configurations():
    m = pinlocal.load(os.path.join(MODELS, "rssr.urdf"))
    rng = np.random.default_rng(0)
    for _ in range(5):
        start = rng.uniform(-0.3, 0.3, m.n)
        assert m.closure_residual(start) > 1e-3
        a = assemble(m, start)
        assert a.closure_residual() < 1e-12
        assert _pin_closure_error(a) < 1e-12
        # near the start: no farther than the known closed configuration q = 0
        assert np.linalg.norm(np.array(a.q0) - start) <= np.linalg.norm(start) + 1e-12
        assert a.joints == m.joints and a.loops == m.loops      # only q0 changes (no gimbal lock here)
        assert _rank(a) == 6


def test_assemble_a_model_that_is_open_at_zero(tmp_path):
    """An RRR chain whose end is pinned off its q = 0 position (like the corpus robots)."""
    (tmp_path / "robot.urdf").write_text(textwrap.dedent("""\
        <robot name="rrr">
          <link name="ground"/><link name="a"/><link name="b"/><link name="c"/><link name="tip"/>
          <joint name="j1" type="revolute"><parent link="ground"/><child link="a"/><origin xyz="0 0 0"/>
            <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
          <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/>
            <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
          <joint name="j3" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 1 0"/>
            <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
          <joint name="t" type="fixed"><parent link="c"/><child link="tip"/><origin xyz="-0.5 0 0"/></joint>
        </robot>"""))
    (tmp_path / "robot.yaml").write_text("closed_loop: [['ground', 'tip']]\ntype: ['6d']\nname_mot: ['j1']\n")
    m = pinlocal.load(str(tmp_path / "robot.urdf"))
    assert m.closure_residual() > 0.1
    a = assemble(m)
    assert _pin_closure_error(a) < 1e-12
    # planar 3R welded to the ground at a point of its workspace: rank 3, rigid (DOF 0)
    assert _rank(a) == 3 and a.n == 3


def test_cannot_assemble_raises():
    m = pinlocal.load(os.path.join(MODELS, "four_bar.toml")).substituted()
    from dataclasses import replace
    C = np.eye(4)
    C[0, 3] = 10.0            # close the 4-bar 10 units away: links of length 1 cannot reach
    bad = replace(m, loops=(replace(m.loops[0], closure=tuple(map(tuple, C))),))
    with pytest.raises(NotClosedError, match="cannot assemble"):
        assemble(bad)


GIMBAL = """\
<robot name="gimbal">
  <link name="ground"/><link name="arm"/><link name="arm_tip"/><link name="anchor"/>
  <joint name="swing" type="revolute"><parent link="ground"/><child link="arm"/><origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="arm"/><child link="arm_tip"/><origin xyz="0 0 0"/></joint>
  <joint name="a" type="fixed"><parent link="ground"/><child link="anchor"/><origin xyz="0 0 0"/></joint>
</robot>
"""


def test_gimbal_lock_of_a_closure_sphere_is_not_reported(tmp_path):
    """A revolute about y whose point on the axis is pinned (3d): the closure sphere (x, y, z axes)
    follows the arm, R_sphere = R_y(swing).  At swing = pi/2 the sphere's middle angle is pi/2: the
    x-y-z chart is singular there (spurious rank 2), the linkage is not (rank 3, one DOF: the swing)."""
    (tmp_path / "robot.urdf").write_text(GIMBAL)
    (tmp_path / "robot.yaml").write_text("closed_loop: [['arm_tip', 'anchor']]\ntype: ['3d']\n")
    m = pinlocal.load(str(tmp_path / "robot.urdf"))
    assert m.n == 4 and _rank(m) == 3
    # f = exp(-swing Y_swing) exp(a x) exp(b y) exp(c z) (A on the arm, B = sphere on the ground):
    # closed at swing = pi/2 by (a, b, c) = (0, pi/2, 0), the middle angle at the lock
    q = [np.pi / 2, 0.0, np.pi / 2, 0.0]
    assert m.closure_residual(q) < 1e-15
    locked = assemble(m, q, rebase_spherical=False)
    assert min(gimbal_margins(locked).values()) < 1e-8
    assert _rank(locked) == 2                                   # the artefact
    good = assemble(m, q)                                       # default: re-based
    assert good.q0[1:] == (0.0, 0.0, 0.0) and good.q0[0] == pytest.approx(q[0])
    assert min(gimbal_margins(good).values()) == pytest.approx(1.0)
    assert _rank(good) == 3
    assert good.closure_residual() < 1e-12 and _pin_closure_error(good) < 1e-12
    assert check(good, samples=4).ok


def test_rebase_triple_keeps_the_mechanism():
    """Re-basing the RSSR's ball at an assembled configuration: still closed (also in Pinocchio),
    triple variables 0, same rank and same first-order kernel dimension, check passes."""
    m = pinlocal.load(os.path.join(MODELS, "rssr.urdf"))
    a = assemble(m, [0.4, 0.3, -0.2, 0.5, 0.1, 0, 0, 0])
    b = rebase_triple(a, (1, 2, 3))
    assert b.q0[1:4] == (0.0, 0.0, 0.0)
    assert b.closure_residual() < 1e-12 and _pin_closure_error(b) < 1e-12
    assert _rank(b) == _rank(a) == 6
    assert check(b, samples=4).ok
    # motions: the kernels of J at q0 have the same dimension and the screws of joints not carried
    # by the triple are unchanged
    assert a.joints[0] == b.joints[0] and a.joints[4] == b.joints[4]
    e = expand(b, 2)
    assert len(e.loops) == 1


def test_at_analyses_any_closed_configuration(capsys):
    path = os.path.join(MODELS, "rssr.urdf")
    m = pinlocal.load(path)
    a = assemble(m, [0.4, 0.3, -0.2, 0.5, 0.1, 0, 0, 0])
    q = ",".join(repr(v) for v in a.q0)
    assert main(["expand", path, "--order", "2", f"--at={q}", "--json"]) == 0
    assert '"degree":2' in capsys.readouterr().out
    assert main(["expand", path, "--order", "2", "--at", "0.4,0,0,0,0,0,0,0"]) == 2
    assert "does not close" in capsys.readouterr().err


def test_at_a_gimbal_locked_configuration_is_re_based(tmp_path, capsys):
    """--at Q with a closure sphere at its gimbal lock: analysed as the linkage (rank 3), not the chart."""
    import json
    (tmp_path / "robot.urdf").write_text(GIMBAL)
    (tmp_path / "robot.yaml").write_text("closed_loop: [['arm_tip', 'anchor']]\ntype: ['3d']\n")
    path = str(tmp_path / "robot.urdf")
    q = f"{np.pi / 2!r},0,{np.pi / 2!r},0"
    from pinlocal.assembly import at_configuration
    m = at_configuration(pinlocal.load(path), [float(v) for v in q.split(",")])
    assert _rank(m) == 3 and m.q0[1:] == (0.0, 0.0, 0.0)
    pytest.importorskip("pinlocal.analysis")
    assert main(["analyze", path, f"--at={q}", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["rank"] == 3 and doc["differential_dof"] == 1 and doc["local_dof"] == 1
    assert doc["type"] == "regular"


def test_assemble_holding_the_actuated_joints():
    """Forward kinematics of the RSSR: crank held at 0.3, the rest solved; checked in Pinocchio."""
    m = pinlocal.load(os.path.join(MODELS, "rssr.urdf"))
    start = np.zeros(m.n)
    start[0] = 0.3
    a = assemble(m, start, hold=m.actuated)
    assert a.q0[0] == 0.3
    assert a.closure_residual() < 1e-12 and _pin_closure_error(a) < 1e-12
    with pytest.raises(pinlocal.ModelError, match="hold: 'nope'"):
        assemble(m, start, hold=["nope"])


def test_assemble_holds_the_named_joints_and_reports(tmp_path):
    m = pinlocal.load(os.path.join(MODELS, "rssr.urdf"))
    start = np.random.default_rng(3).uniform(-0.3, 0.3, m.n)
    a, rep = assemble(m, start, hold="inputs", report=True)
    i = m.joint_index("crank")
    assert a.q0[i] == start[i]                 # held exactly
    assert rep.held == ("crank",) and rep.starts >= 1 and rep.residual < 1e-12
    assert _pin_closure_error(a) < 1e-12
    assert rep.configuration == a.q0           # no re-basing in this model
    with pytest.raises(pinlocal.errors.ModelError, match="not a joint"):
        assemble(m, start, hold=["nope"])


def test_assemble_refuses_a_loop_that_cannot_close():
    # a planar 4-bar (bars of length <= 1) whose closure asks its end 10 units away: no closed configuration
    from pinlocal.mechanism import Joint, Loop, Mechanism
    pts = [(0, 0), (1, 0), (1, 1), (0, 1)]
    joints = tuple(Joint(f"j{k}", "revolute", (0, 0, 1, y, -x, 0)) for k, (x, y) in enumerate(pts))
    far = ((1.0, 0.0, 0.0, 10.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    m = Mechanism("far", joints, (Loop("L", (0, 1, 2, 3), (1, 1, 1, 1), far),))
    with pytest.raises(NotClosedError, match="does not close even on its own"):
        assemble(m, time_limit=10)


@pytest.mark.skipif(not os.path.isdir(CORPUS), reason="needs ../shared/corpus")
def test_kangaroo_is_refused_quickly_with_its_reason(capsys):
    # its knee loop closedloop7 (3 revolute joints, a 6d closure) cannot close: one line, exit 2
    path = os.path.join(CORPUS, "kangaroo_like", "robot.urdf")
    assert main(["analyze", path, "--assemble", "--time-limit", "30"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "closedloop7" in err[0] and "does not close even on its own" in err[0]


def test_assemble_cli_prints_the_found_configuration(capsys):
    path = os.path.join(MODELS, "rssr.urdf")
    assert main(["analyze", path, "--assemble", "--at", "0.1,0,0,0,0,0,0,0", "--hold", "crank"]) == 0
    out = capsys.readouterr().out
    line = next(l for l in out.splitlines() if l.startswith("assembled:"))
    assert "holding crank" in line and "q = (0.1," in line
    assert main(["analyze", path, "--hold", "crank"]) == 2
