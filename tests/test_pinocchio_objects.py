"""What Pinocchio 4 hands a user goes into from_pinocchio as it is (issue: the Pinocchio ecosystem).

Every form of the same closures must give the same mechanism: the dict of
buildModelsAndConstraintsFromMJCF, the (point anchors, frame anchors) pair of
buildModelAndConstraintsFromMJCF, generic pin.ConstraintModel wrappers, legacy RigidConstraintModel
lists; desired offsets are refused; actuation from names or an ActuationModel-like object; a
free-flyer root fixed with fix_base (its constraints re-attached) or refused.
"""
from __future__ import annotations

import os
import pickle

import numpy as np
import pinocchio as pin
import pytest

import pinlocal
from pinlocal.errors import ModelError, UnsupportedError
from pinlocal.io.pinocchio import check, constraint_list, from_pinocchio

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BENNETT = os.path.join(ROOT, "models", "bennett_mjcf.xml")


def _same(a, b):
    assert a.joint_names == b.joint_names
    np.testing.assert_allclose(a.screw_array(), b.screw_array(), atol=1e-12)
    assert [(l.joints, l.signs) for l in a.loops] == [(l.joints, l.signs) for l in b.loops]
    for la, lb in zip(a.loops, b.loops):
        np.testing.assert_allclose(np.array(la.closure), np.array(lb.closure), atol=1e-12)


def test_every_form_of_the_mjcf_constraints_gives_the_same_mechanism():
    ref = pinlocal.load(BENNETT)
    model, cdict = pin.buildModelsAndConstraintsFromMJCF(BENNETT)[:2]
    assert isinstance(cdict, dict)
    _same(from_pinocchio(model, cdict), ref)
    model2, points, frames = pin.buildModelAndConstraintsFromMJCF(BENNETT)
    _same(from_pinocchio(model2, (points, frames)), ref)                     # the pair as returned
    _same(from_pinocchio(model2, [pin.ConstraintModel(c) for c in frames]), ref)   # generic wrappers
    legacy = pin.buildModelAndLegacyConstraintsFromMJCF(BENNETT)
    _same(from_pinocchio(legacy[0], list(legacy[1])), ref)
    assert len(constraint_list((points, frames))) == len(points) + len(frames) == 1


def _fourbar_model(root=None):
    """A planar 4-bar as a tree (three joints) plus one 6d closure, optionally on a free-flyer root."""
    m = pin.Model()
    parent = 0
    if root is not None:
        parent = m.addJoint(0, root, pin.SE3.Identity(), "root")
        m.appendBodyToJoint(parent, pin.Inertia.Identity(), pin.SE3.Identity())
    ids = []
    p = parent
    for k, xyz in enumerate(([0, 0, 0], [1, 0, 0], [0, 1, 0])):
        p = m.addJoint(p, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array(xyz, dtype=float)), f"j{k + 1}")
        m.appendBodyToJoint(p, pin.Inertia.Identity(), pin.SE3.Identity())
        ids.append(p)
    j4 = m.addJoint(parent, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([0.0, 1, 0])), "j4")
    m.appendBodyToJoint(j4, pin.Inertia.Identity(), pin.SE3.Identity())
    cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_6D, m, ids[-1], pin.SE3(np.eye(3), np.array([-1.0, 0, 0])),
                                  j4, pin.SE3.Identity(), pin.ReferenceFrame.LOCAL)
    return m, cm


def test_legacy_constraints_and_desired_placement_refused():
    m, cm = _fourbar_model()
    mech = from_pinocchio(m, [cm], actuated=["j1"])
    assert mech.n == 4 and mech.gamma == 1 and mech.closure_residual() < 1e-12 and mech.actuated == ("j1",)
    cm.desired_contact_placement = pin.SE3(np.eye(3), np.array([0.1, 0, 0]))
    with pytest.raises(UnsupportedError, match="desired_contact_placement"):
        from_pinocchio(m, [cm])


def test_unsupported_constraint_models_are_named():
    m, _ = _fourbar_model()
    with pytest.raises(ModelError, match="unsupported constraint model"):
        from_pinocchio(m, ["not a constraint"])


class _ActuationModel:
    """Gepetto's example_parallel_robots.ActuationModel exposes these attributes."""

    def __init__(self, model, names):
        self.mot_joints_ids = [model.getJointId(n) for n in names]


def test_actuation_from_an_actuation_model():
    m, cm = _fourbar_model()
    mech = from_pinocchio(m, [cm], actuated=_ActuationModel(m, ["j1", "j4"]))
    assert mech.actuated == ("j1", "j4")


def test_free_flyer_root_is_fixed_at_its_placement_or_refused():
    m, cm = _fourbar_model(pin.JointModelFreeFlyer())
    with pytest.raises(ModelError, match="free-flyer root.*--fix-base"):
        from_pinocchio(m, [cm])
    fixed = from_pinocchio(m, [cm], fix_base=True)
    plain = from_pinocchio(*_fourbar_model())
    _same(fixed, plain)
    assert check(fixed, samples=4).ok


def test_robot_models_and_mechanisms_pickle():
    mech = pinlocal.load(BENNETT)
    back = pickle.loads(pickle.dumps(mech))
    assert back == mech
    assert back.robot.visual_model() is not None or mech.robot.visual_model() is None
    q = np.random.default_rng(0).uniform(-1, 1, mech.n)
    np.testing.assert_allclose(back.robot.pin_configuration(q), mech.robot.pin_configuration(q))


def test_cli_fix_base_on_an_mjcf_free_joint(tmp_path, capsys):
    from test_mjcf import FOURBAR_CONNECT
    from pinlocal.cli import main
    plain = tmp_path / "plain.xml"
    plain.write_text(FOURBAR_CONNECT)
    free = tmp_path / "free.xml"
    free.write_text(FOURBAR_CONNECT.replace('<body name="base">', '<body name="base">'
                                                                 '<freejoint name="float"/>'))
    assert main(["analyze", str(free)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--fix-base" in err[0]
    a = pinlocal.load(str(free), fix_base=True)
    b = pinlocal.load(str(plain))
    assert a.joint_names == b.joint_names and a.closure_residual() < 1e-12
    assert check(a, samples=3).ok
    assert main(["analyze", str(free), "--fix-base", "--json"]) == 0


def test_readme_pinocchio_objects_example_runs(monkeypatch, capsys):
    import re
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    code = next(c for c in re.findall(r"```python\n(.*?)```", text, re.S) if "buildModelsAndConstraintsFromMJCF" in c)
    monkeypatch.chdir(ROOT)
    exec(compile(code, "README.md", "exec"), {})
    assert capsys.readouterr().out.split() == ["4", "1", "regular"]
