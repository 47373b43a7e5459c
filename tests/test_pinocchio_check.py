"""from_pinocchio and the Pinocchio cross-check on random spatial trees.

Random trees mix revolute (aligned, unaligned, unbounded), prismatic (aligned, unaligned) and
helical (Pinocchio's HX/HY/HZ and HelicalUnaligned) joints and spherical/universal joints, with
random 6d/3d closures.  References: Pinocchio's world joint Jacobians and frame placements
(independent kinematics code) and central finite differences of the loop transforms.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings, strategies as st

from pinlocal.cli import main
from pinlocal.io.pinocchio import build_pinocchio_model, check, from_pinocchio, world_screws
from pinlocal.screws import from_pinocchio as swap, hat

ONE_DOF = ["RX", "RY", "RZ", "RU", "RUB", "PX", "PY", "PZ", "PU", "HX", "HY", "HZ", "HU"]
MULTI = ["SPH", "ZYX", "UNI"]


def _joint_model(kind, rng):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    pitch = float(rng.uniform(-0.3, 0.3))
    return {
        "RX": lambda: pin.JointModelRX(), "RY": lambda: pin.JointModelRY(), "RZ": lambda: pin.JointModelRZ(),
        "RU": lambda: pin.JointModelRevoluteUnaligned(axis),
        "RUB": lambda: pin.JointModelRUBZ(),
        "PX": lambda: pin.JointModelPX(), "PY": lambda: pin.JointModelPY(), "PZ": lambda: pin.JointModelPZ(),
        "PU": lambda: pin.JointModelPrismaticUnaligned(axis),
        "HX": lambda: pin.JointModelHX(pitch), "HY": lambda: pin.JointModelHY(pitch),
        "HZ": lambda: pin.JointModelHZ(pitch), "HU": lambda: pin.JointModelHelicalUnaligned(axis, pitch),
        "SPH": lambda: pin.JointModelSpherical(), "ZYX": lambda: pin.JointModelSphericalZYX(),
        "UNI": lambda: pin.JointModelUniversal(np.array([1.0, 0, 0]), np.array([0, 1.0, 0])),
    }[kind]()


def random_tree(seed, n=7, closures=2, multi=True):
    rng = np.random.default_rng(seed)
    model = pin.Model()
    kinds = ONE_DOF + (MULTI if multi else [])
    for i in range(1, n + 1):
        parent = int(rng.integers(0, i))
        kind = kinds[int(rng.integers(len(kinds)))]
        jid = model.addJoint(parent, _joint_model(kind, rng), pin.SE3.Random(), f"j{i}_{kind}")
        model.appendBodyToJoint(jid, pin.Inertia.Random(), pin.SE3.Identity())
    cms = []
    for c in range(closures):
        j1, j2 = (int(x) for x in rng.choice(n + 1, 2, replace=False))
        kind = pin.ContactType.CONTACT_6D if c % 2 == 0 else pin.ContactType.CONTACT_3D
        cms.append(pin.RigidConstraintModel(kind, model, j1, pin.SE3.Random(), j2, pin.SE3.Random(),
                                            pin.ReferenceFrame.LOCAL))
    return model, cms


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6))
def test_check_passes_on_random_trees(seed):
    model, cms = random_tree(seed)
    mech = from_pinocchio(model, cms)
    res = check(mech, samples=3, seed=seed)
    assert res.ok, res.text()
    assert res.samples == 4


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10**6))
def test_world_screws_are_pinocchio_jacobian_columns(seed):
    """Direct comparison (not through check): 1-DOF joints only, so columns correspond one to one."""
    model, cms = random_tree(seed, n=8, closures=1, multi=False)
    mech = from_pinocchio(model, cms)
    data = model.createData()
    rng = np.random.default_rng(seed)
    q = rng.uniform(-2, 2, mech.n)
    pq = mech.robot.pin_configuration(q)
    pin.computeJointJacobians(model, data, pq)
    S = world_screws(mech, q)
    for i, jm in enumerate(mech.robot.joint_map):
        if jm.kind == "closure":
            continue
        J = np.array(pin.getJointJacobian(model, data, jm.pin_joint, pin.ReferenceFrame.WORLD)).reshape(6, -1)
        assert np.allclose(S[i], swap(J[:, model.joints[jm.pin_joint].idx_v]), atol=1e-12)
    # helical joints are typed helical and have pitch w.v = Pinocchio's pitch
    for i, j in enumerate(mech.joints):
        short = model.joints[mech.robot.joint_map[i].pin_joint].shortname()
        if short.startswith("JointModelH"):
            assert j.type == "helical"
        elif short.startswith("JointModelP"):
            assert j.type == "prismatic"


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10**6))
def test_loop_screws_are_derivatives_of_the_loop_transform(seed):
    """d f_l / dq_j = hat(J_l[:, j]) f_l (seed eq. J), by central differences of f_l."""
    model, cms = random_tree(seed, n=6, closures=2)
    mech = from_pinocchio(model, cms)
    q = np.random.default_rng(seed).uniform(-1.5, 1.5, mech.n)
    J = mech.jacobian(q)
    h = 1e-6
    for l in range(mech.gamma):
        f = mech.loop_transform(l, q)
        for j in range(mech.n):
            e = np.zeros(mech.n)
            e[j] = h
            d = (mech.loop_transform(l, q + e) - mech.loop_transform(l, q - e)) / (2 * h)
            assert np.allclose(d, hat(J[6 * l:6 * l + 6, j]) @ f, atol=1e-7)


def test_loops_follow_the_tree():
    """The loop of a closure is A up to the common ancestor (sign -1), down to B (+1), sphere last."""
    model = pin.Model()
    ids = {}
    for name, parent in [("a", 0), ("b", "a"), ("c", 0), ("d", "c"), ("e", "d")]:
        p = 0 if parent == 0 else ids[parent]
        ids[name] = model.addJoint(p, pin.JointModelRZ(), pin.SE3.Random(), name)
    cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, ids["b"], pin.SE3.Random(),
                                  ids["e"], pin.SE3.Random(), pin.ReferenceFrame.LOCAL)
    mech = from_pinocchio(model, [cm])
    loop = mech.loops[0]
    names = [mech.joint_names[j] for j in loop.joints]
    assert names == ["b", "a", "c", "d", "e", "loop1_sx", "loop1_sy", "loop1_sz"]
    assert loop.signs == (-1, -1, 1, 1, 1, 1, 1, 1)
    assert check(mech, samples=3).ok


def test_screw_model_chains():
    """TOML screw models: one Pinocchio chain per loop reproduces f_l and the loop screws."""
    import pinlocal
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    chains = build_pinocchio_model(m)
    assert [len(c) for c in chains.chains] == [len(lp.joints) for lp in m.loops]
    res = check(m, samples=5)
    assert res.ok and res.mode == "screw chains"


def test_check_detects_a_wrong_screw():
    """Tampering with one screw of the mechanism (not of the pin.Model) is caught."""
    from dataclasses import replace
    import sympy as sp
    model, cms = random_tree(11, n=5, closures=1, multi=False)
    mech = from_pinocchio(model, cms)
    bad = list(mech.joints)
    y = list(bad[2].screw)
    y[4] = sp.Float(float(y[4]) + 1e-3)
    bad[2] = replace(bad[2], screw=tuple(y))
    res = check(replace(mech, joints=tuple(bad)), samples=3)
    assert not res.ok and res.screw_deviation > 1e-4


def test_check_json(capsys):
    import json
    import os
    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "models", "four_bar.toml")
    assert main(["check", path, "--json", "--samples", "2"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ok"] is True and doc["samples"] == 3 and doc["max_deviation"] < 1e-12


def test_helical_screw_model_against_pinocchio(tmp_path):
    """A TOML chain with helical joints (pitch h: translation h per radian, SPEC 2) built as
    Pinocchio HZ joints: loop screws and f_l agree, so the two pitch conventions coincide."""
    import pinlocal
    p = tmp_path / "hel.toml"
    p.write_text(
        'name = "helical chain"\n'
        '[[joint]]\nname = "1"\ntype = "helical"\naxis = [0, 0, 1]\npoint = [0, 0, 0]\npitch = "1/4"\n'
        '[[joint]]\nname = "2"\ntype = "revolute"\naxis = [1, 0, 0]\npoint = [0, 1, 0]\n'
        '[[joint]]\nname = "3"\ntype = "helical"\naxis = [0, 1, 0]\npoint = [1, 0, 2]\npitch = -2\n'
        '[[joint]]\nname = "4"\ntype = "prismatic"\naxis = [0, 0, 1]\n'
        '[[loop]]\nname = "L"\njoints = ["1", "2", "-3", "4"]\n')
    m = pinlocal.load(str(p))
    chains = build_pinocchio_model(m)
    shorts = [chains.model.joints[j].shortname() for j in chains.chains[0]]
    assert shorts == ["JointModelHZ", "JointModelRZ", "JointModelHZ", "JointModelPZ"]
    res = check(m, samples=6)
    assert res.ok, res.text()
    # and Pinocchio's own placement of a helical joint: translation pitch * angle along the axis
    data = chains.model.createData()
    q = np.array([0.7, 0.0, 0.0, 0.0])
    pin.forwardKinematics(chains.model, data, q)
    assert np.allclose(data.oMi[chains.chains[0][0]].translation, [0, 0, 0.25 * 0.7])


def test_docstring_examples():
    import doctest
    import pinlocal.io.pinocchio.reader as mod
    result = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 0


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10**6))
def test_rebased_triples_still_match_pinocchio(seed):
    """Re-basing every spherical triple of a random tree at a random configuration (closed or not)
    keeps the kinematics: check compares against Pinocchio through the new charts."""
    from dataclasses import replace
    from pinlocal.assembly import rebase_triple
    model, cms = random_tree(seed, n=7, closures=2)
    mech = from_pinocchio(model, cms)
    rng = np.random.default_rng(seed)
    m = replace(mech, q0=tuple(rng.uniform(-1.5, 1.5, mech.n)))
    for g in m.robot.spherical_groups:
        m = rebase_triple(m, g)
        assert all(m.q0[i] == 0.0 for i in g)
    res = check(m, samples=3, seed=seed)
    assert res.ok, res.text()
    # f_l' = T_A f_l T_A^-1 (conjugate of the original loop transform at the same physical configuration):
    # the rotation angle of the loop error is unchanged
    q_orig = m.robot.original_configuration(m.q0)
    for l in range(m.gamma):
        f_old, f_new = mech.loop_transform(l, q_orig), m.loop_transform(l)
        assert np.trace(f_new[:3, :3]) == pytest.approx(np.trace(f_old[:3, :3]), abs=1e-9)
