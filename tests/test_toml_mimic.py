"""Mimic joints in TOML screw models: ``mimic = { joint = "j", multiplier = a, offset = b }``.

References: the same linkage with the coupling written out by hand as a :class:`Mimic` of a
Python-built :class:`Mechanism` (the analyses must agree exactly: DOF, type, branches, tangent cone),
and the same linkage with the mimic joint as an independent joint (no coupling at all): the coupled
linkage's branches, extended by ``x_m = a x_j``, must close the written-out loops to the order of the
branch's series, and its tangent rays must be tangent to the written-out model's configuration space.
"""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import sympy as sp

import pinlocal
from pinlocal.expr import is_exact
from pinlocal.analysis import analyze
from pinlocal.cli import main
from pinlocal.errors import ModelError
from pinlocal.mechanism import Joint, Loop, Mechanism, Mimic

# a flat planar 5-bar: revolute joints on the x axis at these abscissae, axes along z
FLAT = (1, 3, 2, 1, 0)
LEADER, A = 1, sp.Rational(1, 2)           # joint 5 follows joint 2 with multiplier 1/2


def _screw(x):
    return (0, 0, 1, 0, -x, 0)


def _toml(tmp_path, mimic='mimic = { joint = "2", multiplier = "1/2", offset = 0.25 }', loops=True, extra=""):
    body = ["ground", "a", "b", "c", "d", "ground"]
    tables = []
    for k, x in enumerate(FLAT):
        tables.append(f'[[joint]]\nname = "{k + 1}"\nscrew = {list(_screw(x))}\n'
                      f'bodies = ["{body[k]}", "{body[k + 1]}"]\n' + (mimic + "\n" if k == 4 else ""))
    text = "name = \"flat 5-bar with a mimic\"\n" + extra + "\n".join(tables)
    if loops:
        text += '\n[[loop]]\nname = "L1"\njoints = ["1", "2", "3", "4", "5"]\n'
    p = tmp_path / "m.toml"
    p.write_text(text)
    return p


def _by_hand():
    """The coupling written out by hand: four variables, joint 5 a Mimic of joint 2 at loop position 5."""
    sc = [tuple(sp.Integer(v) for v in _screw(x)) for x in FLAT]
    joints = tuple(Joint(str(k + 1), "revolute", sc[k]) for k in range(4))
    mim = Mimic("5", "revolute", sc[4], LEADER, A, 0.25)
    loop = Loop("L1", (0, 1, 2, 3, LEADER), (1,) * 5, None, (-1, -1, -1, -1, 0))
    return Mechanism("by hand", joints, (loop,), mimics=(mim,))


def _written_out():
    """No coupling: joint 5 an independent fifth variable."""
    joints = tuple(Joint(str(k + 1), "revolute", tuple(sp.Integer(v) for v in _screw(x))) for k, x in enumerate(FLAT))
    return Mechanism("written out", joints, (Loop("L1", tuple(range(5)), (1,) * 5),))


def _summary(a):
    return (a.exact, a.rank, a.max_rank, a.differential_dof, a.local_dof, a.type, a.singularity, a.components,
            a.cone.dimension, [tuple(v) for v in a.cone.exact_lines], a.cone.sequence,
            [(tuple(np.round(b.tangent, 12)), b.smooth, b.ramification) for b in a.branches], a.certified)


def test_toml_mimic_is_read_as_a_coupling_exactly(tmp_path):
    m = pinlocal.load(_toml(tmp_path))
    assert m.n == 4 and m.joint_names == ["1", "2", "3", "4"] and m.exact
    (mi,) = m.mimics
    assert (mi.name, mi.leader, mi.multiplier, mi.offset, mi.bodies) == ("5", LEADER, A, 0.25, ("d", "ground"))
    assert is_exact(mi.multiplier)                           # exact rationals stay exact (Fraction, no float)
    assert m.loops[0].joints == (0, 1, 2, 3, 1) and m.loops[0].mimic == (-1, -1, -1, -1, 0)


def test_toml_mimic_analyses_like_the_coupling_written_out_by_hand(tmp_path):
    a_toml = analyze(pinlocal.load(_toml(tmp_path)))
    a_hand = analyze(_by_hand())
    assert _summary(a_toml) == _summary(a_hand)
    # not a trivial case: an exact bifurcation of the coupled linkage
    assert (a_toml.exact, a_toml.type, a_toml.local_dof, len(a_toml.branches)) == (True, "bifurcation", 1, 4)


def test_loops_from_bodies_include_the_mimic_edge(tmp_path):
    with_loops = pinlocal.load(_toml(tmp_path, loops=True))
    from_bodies = pinlocal.load(_toml(tmp_path, loops=False))
    # the same cycle, possibly traversed from another joint and in the other sense
    assert from_bodies.mimics == with_loops.mimics
    assert _summary(analyze(from_bodies))[:11] == _summary(analyze(with_loops))[:11]


def test_coupled_branches_are_motions_of_the_uncoupled_linkage(tmp_path):
    """Independent of the mimic code: extend each branch by x5 = a x2 and close the written-out loop."""
    a = analyze(pinlocal.load(_toml(tmp_path)))
    ext = _written_out()
    ext_a = analyze(ext)
    for b in a.branches:
        t = np.append(b.tangent, float(A) * b.tangent[LEADER])
        assert np.linalg.norm(ext.jacobian() @ t) < 1e-12              # tangent to the uncoupled V
        for s in (5e-2, 1e-2):
            x = b.predict(s)
            # the branch's series closes the loop to high order (a point off V by O(s^2) would leave that)
            assert ext.closure_residual(np.append(x, float(A) * x[LEADER])) < 1e-14 + s ** 3
    assert ext_a.local_dof == 2             # the coupling really cuts the uncoupled V down


def test_consistent_coupling_moves_and_inconsistent_one_locks(tmp_path):
    # the seed's folded 4-bar (models/four_bar.toml): its branches have x4 = -x1 and x4 = 0
    text = textwrap.dedent("""
        [[joint]]
        name = "1"
        screw = [0, 0, 1, 0, -1, 0]
        [[joint]]
        name = "2"
        screw = [0, 0, 1, 0, -2, 0]
        [[joint]]
        name = "3"
        screw = [0, 0, 1, 0, -1, 0]
        [[joint]]
        name = "4"
        screw = [0, 0, 1, 0, 0, 0]
        mimic = { joint = "1", multiplier = MULT }
        [[loop]]
        joints = ["1", "2", "3", "4"]
        """)
    p = tmp_path / "fb.toml"
    p.write_text(text.replace("MULT", "-1"))
    keep = analyze(pinlocal.load(p))
    assert (keep.differential_dof, keep.local_dof, keep.type) == (1, 1, "regular")
    np.testing.assert_allclose(abs(keep.branches[0].tangent), np.full(3, 3 ** -0.5), atol=1e-12)
    p.write_text(text.replace("MULT", '"1/3"'))
    lock = analyze(pinlocal.load(p))
    assert (lock.exact, lock.differential_dof, lock.local_dof, lock.type) == (True, 1, 0, "isolated")


@pytest.mark.parametrize("mimic, field, words", [
    ('mimic = { joint = "9" }', "joint '5'.mimic.joint", "unknown joint '9'"),
    ('mimic = { joint = "5" }', "joint '5'.mimic.joint", "cannot mimic itself"),
    ('mimic = { joint = "2", multiplier = "two" }', "joint '5'.mimic.multiplier", ""),
    ('mimic = { joint = "2", multiplier = "L" }', "joint '5'.mimic.multiplier", "must be a number"),
    ('mimic = { joint = "2", multiplier = true }', "joint '5'.mimic.multiplier", "boolean"),
    ('mimic = { joint = "2", multiplier = 0 }', "joint '5'.mimic.multiplier", "fixed"),
    ('mimic = { joint = "2", offset = [1] }', "joint '5'.mimic.offset", ""),
    ('mimic = { joint = "2", ratio = 2 }', "joint '5'.mimic", "unknown field 'ratio'"),
    ('mimic = "2"', "joint '5'.mimic", "expected a table"),
    ('mimic = { joint = "2" }\nactuated = true', "joint '5'.actuated", "driven by its leader '2'"),
])
def test_bad_mimic_is_one_line_naming_file_and_field(tmp_path, capsys, mimic, field, words):
    p = _toml(tmp_path, mimic=mimic, extra="[parameters]\nL = 1\n")
    with pytest.raises(ModelError) as exc:
        pinlocal.load(p)
    msg = str(exc.value)
    assert msg.startswith(f"{p}: {field}") and words in msg and "\n" not in msg
    assert main(["analyze", str(p)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == f"pinlocal: {msg}\n"


def test_cli_exit_status_on_a_bad_mimic(tmp_path):
    p = _toml(tmp_path, mimic='mimic = { joint = "nope" }')
    r = subprocess.run([sys.executable, "-m", "pinlocal.cli", "analyze", str(p)], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip() == f"pinlocal: {p}: joint '5'.mimic.joint: unknown joint 'nope'"


def test_mimic_of_a_mimic_and_cycles_are_refused(tmp_path):
    base = _toml(tmp_path, mimic='mimic = { joint = "4" }').read_text()
    chain = base.replace('name = "4"\n', 'name = "4"\nmimic = { joint = "3" }\n')
    cycle = base.replace('name = "4"\n', 'name = "4"\nmimic = { joint = "5" }\n')
    for text in (chain, cycle):
        p = tmp_path / "bad.toml"
        p.write_text(text)
        with pytest.raises(ModelError, match=r"joint '[45]'.mimic.joint: '[45]' is itself a mimic joint"):
            pinlocal.load(p)


def test_reports_name_the_mimic_position_and_merge_its_terms(tmp_path, capsys):
    p = _toml(tmp_path, mimic='mimic = { joint = "2", multiplier = 0.5 }')        # floating coefficients
    assert main(["expand", str(p), "--order", "2", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    loop = doc["loops"][0]
    assert loop["joints"] == ["1", "2", "3", "4", "5"]
    for term in loop["terms"]:
        for row in term["matrix"]:
            for entry in row:
                exps = [tuple(e) for e, _ in entry]
                assert len(exps) == len(set(exps))            # x2's monomials from positions 2 and 5 merged
    # d f[0][1] = -(x1 + x2 + x3 + x4 + (1/2) x2) (the omega_z of all five positions, x5 = x2/2)
    first = {tuple(e): float(v) for e, v in loop["terms"][0]["matrix"][0][1]}
    assert first == {(1, 0, 0, 0): -1.0, (0, 1, 0, 0): -1.5, (0, 0, 1, 0): -1.0, (0, 0, 0, 1): -1.0}
    assert main(["analyze", str(_toml(tmp_path))]) == 0
    out = capsys.readouterr().out
    assert "mimic joints: 5 = (1/2)*x2 + 0.25" in out.splitlines()[2]


def test_drawing_includes_the_mimic_joint(tmp_path):
    """The generated geometry draws the mimic joint and its bodies where the written-out linkage has them."""
    from pinlocal.viz.geometry import drawn_points, joint_lines, joint_points, linkage_geometry
    folded = [(0, 0, 1, 0, -1, 0), (0, 0, 1, 0, -2, 0), (0, 0, 1, 0, -1, 0), (0, 0, 1, 0, 0, 0)]
    tables = "".join(f'[[joint]]\nname = "{k + 1}"\nscrew = {list(y)}\n' for k, y in enumerate(folded))
    p = tmp_path / "fb.toml"
    p.write_text(tables.replace('name = "4"\n', 'name = "4"\nmimic = { joint = "1", multiplier = -1 }\n')
                 + '[[loop]]\njoints = ["1", "2", "3", "4"]\n')
    m, ext = pinlocal.load(p), pinlocal.load(pinlocal.model_path("four_bar"))
    g, ge = linkage_geometry(m), linkage_geometry(ext)
    assert len(g.anchors) == 4 and len(g.bodies) == len(ge.bodies) == 4
    assert sorted(tuple(sorted(b.joints)) for b in g.bodies) == sorted(tuple(sorted(b.joints)) for b in ge.bodies)
    assert len(joint_lines(g)) == len(joint_lines(ge))
    for t in (0.0, 0.2, -0.4):                      # the rhombus motion x = t (1, -1, 1), x4 = -t
        q = np.array([t, -t, t])
        np.testing.assert_allclose(drawn_points(m, g, q), joint_points(ext, ge, np.append(q, -t)), atol=1e-12)
        assert joint_points(m, g, q).shape == (3, 3)
    from pinlocal.viz.groups import joint_labels
    P = drawn_points(m, g, np.zeros(3))
    texts = [t for _, t in joint_labels(P, ["1", "2", "3", "4"], {0, 1, 2}, 1e-9, 3)]
    assert sorted(texts) == ["1*, 3*", "2*", "4"]        # the mimic joint is labelled, never starred
    long = [f"a_long_joint_name_{k}" for k in range(4)]
    assert sorted(t for _, t in joint_labels(P, long, set(), 1e-9, 3)) == ["x1,x3", "x2"]   # x4 would lie
    out = tmp_path / "fb.png"
    assert main(["show", str(p), "--png", str(out)]) == 0 and out.stat().st_size > 0
