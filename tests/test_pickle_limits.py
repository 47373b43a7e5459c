"""Results pickle (process pools, Dask) and joint limits are kept, reported and respected."""
from __future__ import annotations

import os
import pickle
import textwrap

import numpy as np
import pytest

import pinlocal
from pinlocal.analysis import analyze
from pinlocal.assembly import assemble
from pinlocal.limits import bounds_for, limit_crossing, violations

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = os.path.join(ROOT, "models")


@pytest.mark.parametrize("name", ["four_bar", "double_watt"])
def test_analyses_pickle_and_their_branches_still_predict(name):
    a = analyze(pinlocal.load(pinlocal.model_path(name)))
    back = pickle.loads(pickle.dumps(a))
    assert (back.rank, back.local_dof, back.type) == (a.rank, a.local_dof, a.type)
    assert len(back.branches) == len(a.branches) > 0
    for b0, b1 in zip(a.branches, back.branches):
        np.testing.assert_allclose(b1.predict(0.01), b0.predict(0.01), atol=1e-15)


def test_robot_mechanisms_pickle_with_their_geometry():
    m = pinlocal.load(os.path.join(MODELS, "rssr.urdf"))
    back = pickle.loads(pickle.dumps(m))
    assert back == m
    assert (back.robot.visual_model() is None) == (m.robot.visual_model() is None)
    np.testing.assert_allclose(back.jacobian(), m.jacobian())


LIMITED = """<robot name="limited">
  <link name="ground"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="j1" type="revolute"><parent link="ground"/><child link="a"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 1 0"/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/></joint>
  <joint name="j4" type="continuous"><parent link="ground"/><child link="d"/>
    <origin xyz="0 1 0"/><axis xyz="0 0 1"/></joint>
  <link name="endc"/><joint name="fc" type="fixed"><parent link="c"/><child link="endc"/><origin xyz="-1 0 0"/></joint>
  <link name="endd"/><joint name="fd" type="fixed"><parent link="d"/><child link="endd"/><origin xyz="0 0 0"/></joint>
</robot>
"""


def _limited(tmp_path, lo="-0.5", hi="0.5"):
    p = tmp_path / "robot.urdf"
    p.write_text(LIMITED.format(lo=lo, hi=hi))
    (tmp_path / "robot.yaml").write_text("closed_loop: [['endc', 'endd']]\ntype: ['6d']\nname_mot: ['j1']\n")
    return pinlocal.load(str(p))


def test_limits_are_kept_and_decided(tmp_path):
    m = _limited(tmp_path)
    assert m.limits == ((-0.5, 0.5), None, None, None)       # URDF's 0/0 default and continuous: no limits
    assert violations(m, [0.1, -0.1, 0.1, -0.1]) == []
    hit = violations(m, [0.7, -0.7, 0.7, -0.7])
    assert [(h.joint, h.side) for h in hit] == [("j1", "upper")]
    t, h = limit_crossing(m, [0.0] * 4, [1.0, -1, 1, -1])
    assert t == pytest.approx(0.5) and (h.joint, h.side, h.value) == ("j1", "upper", 0.5)
    assert limit_crossing(m, [0.0] * 4, [0.2, -0.2, 0.2, -0.2]) is None
    lo, hi = bounds_for(m, [0.0] * 4)
    assert (lo[0], hi[0]) == (-0.5, 0.5) and np.isinf(lo[1:]).all()


def test_assembly_respects_the_limits(tmp_path):
    # the parallelogram closes along x = t (1, -1, 1, -1); starting far out, j1 must stay in [-0.5, 0.5]
    m = _limited(tmp_path)
    start = np.array([1.2, -1.0, 1.1, -1.3])
    a = assemble(m, start)
    assert a.closure_residual() < 1e-12
    assert -0.5 <= a.q0[0] <= 0.5


def test_analyze_notes_a_configuration_on_a_limit(tmp_path):
    m = _limited(tmp_path, lo="-0.5", hi="0.0")
    a = analyze(m)                          # q0 = 0: j1 sits on its upper limit; the motion (1, -1, 1, -1) leaves it
    text = " ".join(a.notes)
    assert "on a joint limit" in text and "j1" in text
    assert "leaves the joint limits at once" in text
    inside = analyze(_limited(tmp_path, lo="-0.5", hi="0.5"))
    assert not any("limit" in n for n in inside.notes)
