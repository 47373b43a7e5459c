"""Actuation analysis (SPEC 5.2 `actuation`) against hand-derived planar 5-bars and 3-RPR robots.

Every configuration below is derived in closed form (rational joint positions); the expected
singularity follows from elementary geometry stated next to it, and the higher-order answer
(rigidity order / finite self-motion) is re-derived independently of the seed's engine: second
derivatives of the true loop closure ``f_l(q0 + t x) - I`` by finite differences, ``K^2`` test
``d^2F[x, x] in im dF`` on the linkage with its input coordinates frozen.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

from fractions import Fraction as F

import numpy as np
import pytest

import pinlocal
from pinlocal.actuation import analyze, locked_linkage, welded_linkage
from pinlocal.bodies import body_twist_jacobian, rebased
from pinlocal.io.toml_model import mechanism_from_dict
from pinlocal.motions import LoopClosure, correct, kernel_basis

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# ----------------------------------------------------------------------------- models

def five_bar(O1, A1, P, A2, O2, name="5-bar"):
    """Planar 5R: base joints O1, O2 (inputs), elbows A1, A2, tip P; bodies crank1/2, distal1/2."""
    bodies = [("ground", "crank1"), ("crank1", "distal1"), ("distal1", "distal2"), ("distal2", "crank2"),
              ("ground", "crank2")]
    names = ["base1", "elbow1", "tip", "elbow2", "base2"]
    joints = [{"name": nm, "axis": [0, 0, 1], "point": [p[0], p[1], 0], "bodies": list(b),
               **({"actuated": True} if nm.startswith("base") else {})}
              for nm, p, b in zip(names, (O1, A1, P, A2, O2), bodies)]
    return mechanism_from_dict({"name": name, "joint": joints})


# O1 = (0,0), O2 = (4,0) throughout; output body: distal1 (whole-body twist, SPEC 5.4)
FIVE_BARS = {
    # no three of O1 A1 P / O2 A2 P / A1 P A2 collinear
    "generic": ((0, 0), (0, 2), (2, 4), (5, 2), (4, 0)),
    # A1 = (0,2), P = (2,2), A2 = (4,2) collinear, P between: with the cranks locked P can move
    # vertically to first order; the two circles |P - A1| = 2, |P - A2| = 2 touch at P only
    # (dx = -dy^2/4 and dx = +dy^2/4): blocked at second order
    "type_II": ((0, 0), (0, 2), (2, 2), (4, 2), (4, 0)),
    # O2 = (4,0), A2 = (4,2), P = (4,4) collinear (leg 2 stretched): with distal1 fixed (so P and A1
    # fixed) crank 2 can turn to first order; |O2 P| = 4 = 2 + 2: blocked at second order
    "type_I": ((0, 0), (0, 2), (4, 4), (4, 2), (4, 0)),
    # both: A1 = (4,6), P = (4,4), A2 = (4,2), O2 = (4,0) on the line x = 4
    "both": ((0, 0), (4, 6), (4, 4), (4, 2), (4, 0)),
    # A1 = A2 = (2,2) and equal distal links to P = (2,5): with the cranks locked both distal links
    # turn together about (2,2): a finite self-motion
    "finite_II": ((0, 0), (2, 2), (2, 5), (2, 2), (4, 0)),
}

EXPECTED_5BAR = {   # type_I, type_II, passive_dof, locked finite, locked rigidity order, welded rigidity order
    "generic": (False, False, 0, False, None, None),
    "type_II": (False, True, 1, False, 2, None),
    "type_I": (True, False, 0, False, None, 2),
    "both": (True, True, 1, False, 2, 2),
    "finite_II": (False, True, 1, True, None, None),
}


def _frac(x):
    return f"{x.numerator}/{x.denominator}" if isinstance(x, F) else x


def _fix(d):
    if isinstance(d, dict):
        return {k: _fix(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_fix(v) for v in d]
    return _frac(d)


def three_rpr(B, U, lengths, name="3-RPR"):
    """Planar 3-RPR: base revolute at B_i, prismatic along unit U_i (inputs), platform revolute at B_i + l_i U_i."""
    joints = []
    for i, (b, u, l) in enumerate(zip(B, U, lengths), start=1):
        p = [b[0] + l * u[0], b[1] + l * u[1], 0]
        joints += [{"name": f"R{i}", "axis": [0, 0, 1], "point": [b[0], b[1], 0], "bodies": ["ground", f"leg{i}"]},
                   {"name": f"P{i}", "type": "prismatic", "axis": [u[0], u[1], 0], "bodies": [f"leg{i}", f"rod{i}"],
                    "actuated": True},
                   {"name": f"S{i}", "axis": [0, 0, 1], "point": p, "bodies": [f"rod{i}", "platform"]}]
    return mechanism_from_dict(_fix({"name": name, "joint": joints}))


U345 = [(F(3, 5), F(4, 5)), (F(-4, 5), F(3, 5)), (F(4, 5), F(-3, 5))]
RPR = {
    # leg lines through (0,0) dir (3,4); (10,0) dir (-4,3); (0,10) dir (4,-3): two parallel, one not:
    # not concurrent -> no type II
    "generic": three_rpr([(0, 0), (10, 0), (0, 10)], U345, [5, 5, 5]),
    # leg lines all through C = (0,0); platform (5,0), (0,5), (4,3) not similar to the base
    # (10,0), (0,10), (-8,-6): the platform can turn about C to first order only
    "concurrent": three_rpr([(10, 0), (0, 10), (-8, -6)], [(-1, 0), (0, -1), (F(4, 5), F(3, 5))], [5, 5, 15]),
    # architecture singular: platform = base translated by (3,4) (congruent, hence similar,
    # triangles), all legs parallel and equal: with the legs locked the platform translates on a
    # circle (three parallelograms), a finite self-motion
    "congruent": three_rpr([(0, 0), (4, 0), (0, 4)], [(F(3, 5), F(4, 5))] * 3, [5, 5, 5]),
}


# ----------------------------------------------------------------------------- independent references

def second_order_blocked(mech, frozen, q=None, h=1e-4):
    """With the joints ``frozen`` fixed: (dim of the first-order motions, is the 1-dim motion blocked at order 2).

    K^2 test on the TRUE loop closure F(x) (top 3x4 blocks of f_l - I): x in ker dF with x_frozen = 0
    survives to second order iff d^2F[x, x] lies in dF(free coordinates).  d^2F by central differences.
    """
    system = LoopClosure.at(mech, q)
    n = mech.n
    free = [j for j in range(n) if j not in frozen]
    D = system.jacobian(np.zeros(n))[:, free]
    N = kernel_basis(D, 1e-9)
    if N.shape[1] != 1:
        return N.shape[1], None
    x = np.zeros(n)
    x[free] = N[:, 0]
    H = (system.residual(h * x) + system.residual(-h * x) - 2 * system.residual(np.zeros(n))) / h ** 2
    if np.linalg.norm(H) < 1e-6 * np.linalg.norm(D):      # d^2F[x, x] = 0 up to rounding: not blocked
        return 1, False
    y = np.linalg.lstsq(D, -H, rcond=None)[0]
    gap = np.linalg.norm(D @ y + H) / max(np.linalg.norm(H), 1e-300)
    return 1, bool(gap > 1e-3)


# ----------------------------------------------------------------------------- 5-bar

@pytest.mark.parametrize("case", list(FIVE_BARS))
def test_five_bar_cases(case):
    m = five_bar(*FIVE_BARS[case], name=case)
    a = analyze(m, outputs=["distal1"])          # inputs from `actuated = true`
    act = a.actuation
    t1, t2, passive, finite, rig, wrig = EXPECTED_5BAR[case]
    assert a.exact and act.inputs == ("base1", "base2") and act.outputs == ("distal1",)
    assert (act.type_I, act.type_II, act.at.passive) == (t1, t2, passive)
    assert act.generic.passive == 0 and act.generic.idle == 0 and act.generic.output_mobility == 2
    assert act.at.output_mobility == (1 if t1 else 2)
    assert act.locked.finite == finite and act.locked.rigidity_order == rig
    assert act.welded.rigidity_order == wrig
    # independent: second order of the true loops with the inputs frozen / with distal1's path frozen
    dim, blocked = second_order_blocked(m, [0, 4])
    assert dim == passive
    if passive:
        assert blocked == (not finite)
    doc = act.json()
    assert doc == {"inputs": ["base1", "base2"], "outputs": ["distal1"], "input_mobility": 2 - passive,
                   "output_mobility": 1 if t1 else 2, "passive_dof": passive, "passive_dof_generic": 0,
                   "idle_dof": 0, "type_I": t1, "type_II": t2,
                   "locked": {"local_dof": 1 if finite else 0, "type": "regular" if finite else "isolated",
                              "rigidity_order": rig}}


def test_five_bar_type_I_outputs_fixed_second_order():
    """Leg 2 stretched: with distal1 welded (joints base1, elbow1 frozen) the leg-2 motion is blocked at order 2."""
    m = five_bar(*FIVE_BARS["type_I"])
    dim, blocked = second_order_blocked(m, [0, 1])
    assert (dim, blocked) == (1, True)


def test_five_bar_text_names_the_singularity():
    a = analyze(five_bar(*FIVE_BARS["type_II"]), outputs=["distal1"])
    text = a.actuation.text()
    assert "TYPE II" in text and "shaky, not a self-motion" in text and "both inputs locked" in text
    a = analyze(five_bar(*FIVE_BARS["finite_II"]), outputs=["distal1"])
    assert "FINITE motion" in a.actuation.text()


def test_no_inputs_no_actuation_and_unchanged():
    m = pinlocal.load(pinlocal.model_path("five_bar"))          # no `actuated`
    a = analyze(m)
    assert a.actuation is None
    from pinlocal.analysis import analyze as core
    from pinlocal.report import analysis_json
    doc, ref = analysis_json(a), analysis_json(core(m))
    assert doc["actuation"] is None and doc == ref


def test_inputs_override_and_errors():
    m = five_bar(*FIVE_BARS["type_II"])
    a = analyze(m, inputs=["elbow1", "base2"], outputs=["distal1"])
    assert a.actuation.inputs == ("elbow1", "base2")
    assert a.actuation.type_II is False          # elbow1, base2 locked: triangle O1 P A2 (not collinear), rigid
    with pytest.raises(pinlocal.ModelError, match="not a joint"):
        analyze(m, inputs=["nope"])
    with pytest.raises(pinlocal.ModelError, match="not a body"):
        analyze(m, outputs=["nope"])
    with pytest.raises(pinlocal.ModelError, match="ground"):
        analyze(m, outputs=["ground"])


# ----------------------------------------------------------------------------- 3-RPR

def test_three_rpr_generic():
    act = analyze(RPR["generic"]).actuation
    assert (act.at.passive, act.type_II, act.locked.local_dof, act.locked.type) == (0, False, 0, "isolated")
    assert act.at.input_mobility == 3


def test_three_rpr_concurrent_legs_type_II_shaky():
    m = RPR["concurrent"]
    act = analyze(m, outputs=["platform"]).actuation
    assert act.type_II and act.at.passive == 1 and act.generic.passive == 0
    assert act.locked.finite is False and act.locked.rigidity_order == 2
    assert act.type_I is False
    # the extra motion turns the platform about C = (0,0): its twist has v = C x w = 0
    w = body_twist_jacobian(m, "platform") @ act.type2_motion[:, 0]
    assert abs(w[2]) > 1e-6 and np.allclose(w[3:], 0, atol=1e-9 * abs(w[2]))
    assert second_order_blocked(m, [1, 4, 7]) == (1, True)


def test_three_rpr_congruent_platform_self_motion():
    m = RPR["congruent"]
    act = analyze(m, outputs=["platform"]).actuation
    assert act.type_II and act.locked.finite and act.locked.local_dof == 1
    assert second_order_blocked(m, [1, 4, 7]) == (1, False)
    # the self-motion is a pure translation of the platform (omega = 0) ...
    w = body_twist_jacobian(m, "platform") @ act.type2_motion[:, 0]
    assert np.allclose(w[:3], 0, atol=1e-9) and np.linalg.norm(w[3:]) > 1e-6
    # ... and finite: trace it on the true loops with the legs frozen, 0.3 rad of leg rotation
    lk = locked_linkage(m, None, [1, 4, 7])
    system = LoopClosure.at(lk)
    x = np.zeros(lk.n)
    x[[0, 2, 4]] = 0.3                       # R1, R2, R3 turn together; S_i turn back
    x[[1, 3, 5]] = -0.3
    xc, res, ok = correct(system, x)
    assert ok and np.allclose(xc, x, atol=1e-9)


# ----------------------------------------------------------------------------- derived linkages

def test_rebased_has_the_same_local_analysis():
    """generic 4-bar at a closed q != 0: analyze(rebased(m, q)) == analyze(m, q)."""
    from pinlocal.analysis import analyze as core
    from pinlocal.assembly import assemble
    m = pinlocal.load(pinlocal.model_path("five_bar"))
    q = assemble(m, np.array([0.3, -0.2, 0.1, 0.0, 0.0]), hold=["1", "2"]).q0
    r = rebased(m, q)
    assert r.q0 is None and r.closure_residual() < 1e-12
    a, b = core(m, q=q), core(r)
    assert (a.rank, a.local_dof, a.type) == (b.rank, b.local_dof, b.type)
    # the re-based screws are the body-graph world screws at q: link3's twist Jacobian agrees
    assert np.allclose(body_twist_jacobian(m, "link3", q), body_twist_jacobian(r, "link3"), atol=1e-12)


def test_welded_linkage_adds_one_loop_per_output():
    m = five_bar(*FIVE_BARS["generic"])
    w = welded_linkage(m, None, ["distal1"])
    assert w.gamma == 2 and [w.joints[j].name for j in w.loops[1].joints] == ["base1", "elbow1"]


# ----------------------------------------------------------------------------- seed linkages, Bennett

def test_seed_four_bar_input_1_is_type_II_shaky():
    """Folded rhombus, joint 1 driven: ker J ∩ {x1 = 0} = span(0, 1, -1, ...) (dim 1), nearby 0;
    locked: joints 2, 3, 4 at x = 2L, L, 0 collinear, a flat triangle (second-order rigid)."""
    m = pinlocal.load(pinlocal.model_path("four_bar"))
    act = analyze(m, inputs=["1"]).actuation
    assert act.type_II and act.at.passive == 1 and act.generic.passive == 0
    assert act.constraint                              # rank 2 at q0, 3 nearby
    assert act.locked.type == "isolated" and act.locked.rigidity_order == 2
    assert second_order_blocked(m.substituted(), [0]) == (1, True)


def test_bennett_driven_regular():
    act = analyze(pinlocal.load(pinlocal.model_path("bennett")), inputs=["1"]).actuation
    assert (act.at.input_mobility, act.at.passive, act.type_II, act.locked.type) == (1, 0, False, "isolated")


def test_double_watt_input_1():
    """Cusp of the seed's double-Watt (d = 2, local DOF 1): with x1 fixed, ker J keeps a direction."""
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    act = analyze(m, inputs=["1"]).actuation
    red_kernel = act.at.kernel
    assert red_kernel == 2 and act.generic.kernel == 1 and act.constraint
    dim, blocked = second_order_blocked(m, [0])
    assert act.at.passive == dim
    assert act.type_II == (dim > act.generic.passive)
    if act.type_II and blocked is not None:
        assert (act.locked.rigidity_order == 2) == blocked


# ----------------------------------------------------------------------------- robots: Pinocchio frames

@pytest.mark.parametrize("name", ["four_bar.urdf", "double_watt.urdf", "rssr.urdf"])
def test_frame_jacobian_matches_body_graph(name):
    pytest.importorskip("pinocchio")
    from pinlocal.io.frames import frame_body, frame_jacobian
    m = pinlocal.load(pinlocal.model_path(name))
    rng = np.random.default_rng(1)
    links = {j.bodies[1] for j in m.joints if "#" not in j.bodies[1]}
    for q in [None, rng.uniform(-2, 2, m.n)]:
        for link in links:
            A = frame_jacobian(m, link, q)
            B = body_twist_jacobian(m, frame_body(m, link), q)
            assert np.allclose(A, B, atol=1e-12), link


def test_frame_jacobian_against_finite_differences_of_placements():
    """Omega-first world twist = vee(dP P^-1) of Pinocchio's own frame placement."""
    pin = pytest.importorskip("pinocchio")
    from pinlocal.io.frames import frame_jacobian
    from pinlocal.screws import inverse_transform, vee
    m = pinlocal.load(pinlocal.model_path("rssr.urdf"))
    model = m.robot.model
    data = model.createData()
    fid = model.getFrameId("coupler")
    q = np.random.default_rng(2).uniform(-1, 1, m.n)
    q[5:] = 0.0                                   # the closure sphere joints carry no Pinocchio body

    def placement(qq):
        pin.framesForwardKinematics(model, data, m.robot.pin_configuration(qq))
        return np.array(data.oMf[fid].homogeneous)
    J = frame_jacobian(m, "coupler", q)
    h = 1e-6
    for j in range(5):
        e = np.zeros(m.n)
        e[j] = h
        dP = (placement(q + e) - placement(q - e)) / (2 * h)
        assert np.allclose(vee(dP @ inverse_transform(placement(q))), J[:, j], atol=1e-7)


# ----------------------------------------------------------------------------- CLI

def _cli(*args):
    env = dict(os.environ, PYTHONPATH=ROOT)
    return subprocess.run([sys.executable, "-m", "pinlocal.cli", *args], capture_output=True, text=True, env=env,
                          cwd=ROOT)


def _write_toml(tmp_path, m_points, name="fb.toml"):
    lines = ['name = "5-bar"']
    for nm, p, b, act in zip(["base1", "elbow1", "tip", "elbow2", "base2"], m_points,
                             [("ground", "crank1"), ("crank1", "distal1"), ("distal1", "distal2"),
                              ("distal2", "crank2"), ("ground", "crank2")], [1, 0, 0, 0, 1]):
        lines += ["[[joint]]", f'name = "{nm}"', "axis = [0, 0, 1]", f"point = [{p[0]}, {p[1]}, 0]",
                  f'bodies = ["{b[0]}", "{b[1]}"]'] + (["actuated = true"] if act else [])
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_cli_json_actuation(tmp_path):
    path = _write_toml(tmp_path, FIVE_BARS["both"])
    r = _cli("analyze", path, "--outputs", "distal1", "--json")
    assert r.returncode == 0, r.stderr
    act = json.loads(r.stdout)["actuation"]
    assert act["type_I"] is True and act["type_II"] is True and act["locked"]["rigidity_order"] == 2
    r = _cli("analyze", path, "--inputs", "base1,elbow2", "--json")
    act = json.loads(r.stdout)["actuation"]
    assert act["inputs"] == ["base1", "elbow2"] and act["outputs"] == [] and act["type_I"] is None
    assert act["output_mobility"] is None and act["idle_dof"] is None


@pytest.mark.parametrize("flags,needle", [(["--inputs", "zz"], "zz"), (["--outputs", "zz"], "zz")])
def test_cli_bad_names_exit_2(tmp_path, flags, needle):
    path = _write_toml(tmp_path, FIVE_BARS["generic"])
    r = _cli("analyze", path, *flags)
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_toml_actuated_must_be_bool(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[[joint]]\nname = "a"\naxis = [0, 0, 1]\npoint = [0, 0, 0]\nbodies = ["ground", "b"]\n'
                    'actuated = "yes"\n[[joint]]\nname = "c"\naxis = [0, 0, 1]\npoint = [1, 0, 0]\n'
                    'bodies = ["b", "ground"]\n')
    r = _cli("analyze", str(path))
    assert r.returncode == 2 and "actuated" in r.stderr


def test_yaml_outputs_key(tmp_path):
    pytest.importorskip("pinocchio")
    import shutil
    shutil.copy(os.path.join(ROOT, "models", "four_bar.urdf"), tmp_path / "fb.urdf")
    (tmp_path / "fb.yaml").write_text("closed_loop: [['closedloop1_A', 'closedloop1_B']]\ntype: ['6d']\n"
                                      "name_mot: ['1']\noutputs: ['l2']\n")
    m = pinlocal.load(str(tmp_path / "fb.urdf"))
    assert m.outputs == ("l2",) and m.actuated == ("1",)
    act = analyze(m).actuation
    assert act.outputs == ("l2",) and act.type_II      # the folded rhombus with joint 1 driven
    (tmp_path / "fb.yaml").write_text("closed_loop: [['closedloop1_A', 'closedloop1_B']]\nname_mot: ['1']\n"
                                      "outputs: ['nope']\n")
    with pytest.raises(pinlocal.ModelError, match="outputs 'nope'"):
        pinlocal.load(str(tmp_path / "fb.urdf"))


# ----------------------------------------------------------------------------- units, robots without inputs

@pytest.mark.parametrize("scale", [1e-3, 1.0, 250.0])
@pytest.mark.parametrize("case", ["type_II", "both", "finite_II"])
def test_answers_do_not_depend_on_the_unit_of_length(case, scale):
    """The same 5-bar drawn in floats at another scale: the same actuation document (floating mode)."""
    pts = [(x * scale, y * scale) for x, y in FIVE_BARS[case]]
    m = five_bar(*[tuple(float(v) for v in p) for p in pts])
    ref = analyze(five_bar(*FIVE_BARS[case]), outputs=["distal1"]).actuation.json()
    a = analyze(m, outputs=["distal1"])
    assert not a.exact and a.actuation.json() == ref


def test_margin_vanishes_at_the_singularity_only():
    gen = analyze(five_bar(*FIVE_BARS["generic"]), outputs=["distal1"]).actuation.margins
    t2 = analyze(five_bar(*FIVE_BARS["type_II"]), outputs=["distal1"]).actuation.margins
    t1 = analyze(five_bar(*FIVE_BARS["type_I"]), outputs=["distal1"]).actuation.margins
    assert min(gen) > 1e-2 and t2[0] < 1e-12 < t2[1] and t1[1] < 1e-12 < t1[0]


def test_robot_without_name_mot_unchanged_and_mjcf_body_outputs():
    pytest.importorskip("pinocchio")
    from pinlocal.analysis import analyze as core
    from pinlocal.report import analysis_json
    m = pinlocal.load(pinlocal.model_path("bennett_mjcf.xml"))
    assert m.actuated == ()
    a = analyze(m)
    assert a.actuation is None and analysis_json(a) == analysis_json(core(m))
    act = analyze(m, inputs=["1"], outputs=["l2"]).actuation        # MJCF body names
    assert (act.at.input_mobility, act.at.output_mobility, act.type_I, act.type_II) == (1, 1, False, False)


# ----------------------------------------------------------------------------- property: aligned distal links

from hypothesis import example, given, settings, strategies as st  # noqa: E402

_pt = st.tuples(st.integers(-4, 4), st.integers(-4, 4))


def _cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


@settings(max_examples=15, deadline=None)
@given(O1=_pt, O2=_pt, A1=_pt, A2=_pt, t=st.sampled_from([F(1, 3), F(1, 2), F(3, 4), F(2), F(-1, 2), F(5, 2)]))
@example(O1=(0, 3), O2=(0, 0), A1=(-4, 2), A2=(-3, 2), t=F(1, 3))  # once failed: kept as a regression
def test_aligned_distal_links_are_shaky_type_II(O1, O2, A1, A2, t):
    """P = A1 + t (A2 - A1) (t not 0, 1): the two circles about the locked elbows touch at P only
    (tangent, different curvatures), so the tip moves to first order and is blocked at second order."""
    from hypothesis import assume
    assume(A1 != A2 and _cross(A1, A2, O1) != 0 and _cross(A1, A2, O2) != 0 and O1 != O2)
    P = (A1[0] + t * (A2[0] - A1[0]), A1[1] + t * (A2[1] - A1[1]))
    m = mechanism_from_dict(_fix({"name": "5-bar", "joint": [
        {"name": nm, "axis": [0, 0, 1], "point": [p[0], p[1], 0], "bodies": list(b),
         **({"actuated": True} if nm.startswith("base") else {})}
        for nm, p, b in zip(["base1", "elbow1", "tip", "elbow2", "base2"], (O1, A1, P, A2, O2),
                            [("ground", "crank1"), ("crank1", "distal1"), ("distal1", "distal2"),
                             ("distal2", "crank2"), ("ground", "crank2")])]}))
    act = analyze(m).actuation
    assert act.type_II and act.at.passive == 1 and act.generic.passive == 0
    assert act.locked.finite is False and act.locked.rigidity_order == 2


def test_generic_values_sampled_on_a_large_robot():
    """Stewart-Gough (36 joints, 6 legs UPS): 6 nearby points found (the kernel basis of the reduction is
    not unit: the predictors are scaled to the sampling radius); no idle motion (no rod spin in UPS legs)."""
    m = pinlocal.load(pinlocal.model_path("stewart_gough"))
    legs = [j.name for j in m.joints if j.type == "prismatic"]
    act = analyze(m, inputs=legs, outputs=["platform"]).actuation
    assert act.samples == 6 and not act.notes
    assert (act.generic.passive, act.generic.idle, act.generic.output_mobility) == (0, 0, 6)
    assert act.type_I is False and act.type_II is False
