"""TOML loader and ``pinlocal expand``: bad input (SPEC 5: exit 2, one line naming file and field),
JSON contract (SPEC 5.1), and the printed terms against f_l itself (numerically)."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from fractions import Fraction

import numpy as np
import pytest

import pinlocal
from pinlocal.cli import main

GOOD_JOINTS = """
[[joint]]
name = "a"
axis = [0, 0, 1]
point = [0, 0, 0]

[[joint]]
name = "b"
axis = [0, 0, 1]
point = [1, 2, 0]

[[joint]]
name = "c"
axis = [0, 0, 1]
point = [4, 3, 0]
"""
GOOD_LOOP = '\n[[loop]]\nname = "L"\njoints = ["a", "b", "c"]\n'

# (id, file text, substrings the one-line message must contain besides the file name)
BAD = [
    ("unknown joint in loop", GOOD_JOINTS + '\n[[loop]]\nname = "L"\njoints = ["a", "b", "zz"]\n',
     ["loop 'L'", "joints", "zz"]),
    ("zero axis", GOOD_JOINTS.replace("axis = [0, 0, 1]\npoint = [1, 2, 0]", "axis = [0, 0, 0]\npoint = [1, 2, 0]")
     + GOOD_LOOP, ["joint 'b'", "axis", "zero"]),
    ("non-unit axis", GOOD_JOINTS.replace("axis = [0, 0, 1]\npoint = [4, 3, 0]", "axis = [0, 1, 1]\npoint = [4, 3, 0]")
     + GOOD_LOOP, ["joint 'c'", "axis", "unit"]),
    ("non-unit float axis", GOOD_JOINTS.replace("axis = [0, 0, 1]\npoint = [4, 3, 0]",
                                                "axis = [0.6, 0.8, 0.01]\npoint = [4, 3, 0]")
     + GOOD_LOOP, ["joint 'c'", "axis", "unit"]),
    ("malformed toml", GOOD_JOINTS.replace("[[joint]]\nname = \"b\"", "[[joint]\nname = \"b\"") + GOOD_LOOP,
     ["malformed TOML", "line"]),
    ("code in expression", GOOD_JOINTS.replace('point = [1, 2, 0]',
                                               "point = [\"__import__('os').system('touch {pwned}')\", 2, 0]")
     + GOOD_LOOP, ["joint 'b'", "point[0]", "arithmetic"]),
    ("attribute access", GOOD_JOINTS.replace('point = [1, 2, 0]', 'point = ["L.real", 2, 0]')
     + '\n[parameters]\nL = 1\n' + GOOD_LOOP, ["joint 'b'", "point[0]"]),
    ("power operator", GOOD_JOINTS.replace('point = [1, 2, 0]', 'point = ["9**9**9", 2, 0]') + GOOD_LOOP,
     ["joint 'b'", "point[0]", "arithmetic"]),
    ("unknown parameter", GOOD_JOINTS.replace('point = [1, 2, 0]', 'point = ["2*M", 2, 0]')
     + '\n[parameters]\nL = 1\n' + GOOD_LOOP, ["joint 'b'", "point[0]", "unknown parameter 'M'"]),
    ("division by zero", GOOD_JOINTS.replace('point = [1, 2, 0]', 'point = ["1/(2-2)", 2, 0]') + GOOD_LOOP,
     ["joint 'b'", "point[0]", "division by zero"]),
    ("overflowing decimal", GOOD_JOINTS.replace('point = [1, 2, 0]', 'point = ["1e400", 2, 0]') + GOOD_LOOP,
     ["joint 'b'", "point[0]", "finite"]),
    ("unknown joint type", GOOD_JOINTS.replace('name = "b"', 'name = "b"\ntype = "spherical"') + GOOD_LOOP,
     ["joint 'b'", "type", "spherical"]),
    ("unknown joint field", GOOD_JOINTS.replace('name = "b"', 'name = "b"\nangle = 3') + GOOD_LOOP,
     ["joint[2]", "angle"]),
    ("unknown loop field", GOOD_JOINTS + GOOD_LOOP + "closure = 1\n", ["loop 'L'", "closure"]),
    ("unknown top-level field", "loops = 1\n" + GOOD_JOINTS + GOOD_LOOP, ["loops"]),
    ("point of wrong length", GOOD_JOINTS.replace('point = [1, 2, 0]', 'point = [1, 2]') + GOOD_LOOP,
     ["joint 'b'", "point", "3"]),
    ("missing point", GOOD_JOINTS.replace('point = [1, 2, 0]\n', '') + GOOD_LOOP, ["joint 'b'", "point"]),
    ("parameter value not a number", GOOD_JOINTS + '\n[parameters]\nL = "abc"\n' + GOOD_LOOP,
     ["parameters.L", "number"]),
    ("no loops, no bodies", GOOD_JOINTS, ["bodies"]),
    ("disconnected bodies", GOOD_JOINTS.replace('name = "a"', 'name = "a"\nbodies = ["ground", "x"]')
     .replace('name = "b"', 'name = "b"\nbodies = ["x", "ground"]')
     .replace('name = "c"', 'name = "c"\nbodies = ["u", "v"]'), ["body", "not connected"]),
    ("joint twice in a loop", GOOD_JOINTS + '\n[[loop]]\nname = "L"\njoints = ["a", "b", "-a"]\n',
     ["loop 'L'", "twice"]),
    ("no joints", 'name = "empty"\n', ["joint"]),
]


def _run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _assert_one_line_error(code, out, err, path, needles):
    assert code == 2, err
    assert out == ""
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert os.path.basename(path) in lines[0], lines[0]
    for n in needles:
        assert n in lines[0], (n, lines[0])


@pytest.mark.parametrize("label,text,needles", BAD, ids=[b[0] for b in BAD])
def test_bad_model_exit_2_one_line(tmp_path, capsys, label, text, needles):
    pwned = tmp_path / "pwned"
    path = tmp_path / "model.toml"
    path.write_text(text.replace("{pwned}", str(pwned)))
    code, out, err = _run(["expand", str(path), "--order", "2"], capsys)
    _assert_one_line_error(code, out, err, str(path), needles)
    assert not pwned.exists()


def test_code_in_expression_is_never_executed_subprocess(tmp_path):
    """Through the installed console entry point: nothing executed, no traceback, exit 2."""
    pwned = tmp_path / "pwned"
    path = tmp_path / "evil.toml"
    path.write_text(GOOD_JOINTS.replace('point = [1, 2, 0]',
                                        f"point = [\"__import__('os').system('touch {pwned}')\", 2, 0]")
                    + GOOD_LOOP)
    r = subprocess.run([sys.executable, "-m", "pinlocal.cli", "expand", str(path), "--order", "2"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "evil.toml" in r.stderr and "Traceback" not in r.stderr
    assert not pwned.exists()


@pytest.mark.parametrize("order", ["0", "-3"])
def test_order_below_one(capsys, order):
    path = pinlocal.model_path("four_bar")
    code, out, err = _run(["expand", path, "--order", order], capsys)
    _assert_one_line_error(code, out, err, path, ["--order"])


def test_missing_file(tmp_path, capsys):
    path = str(tmp_path / "nothere.toml")
    code, out, err = _run(["expand", path, "--order", "2"], capsys)
    _assert_one_line_error(code, out, err, path, ["no such file"])


def test_not_utf8(tmp_path, capsys):
    path = tmp_path / "bin.toml"
    path.write_bytes(b"\xff\xfe\x00garbage")
    code, out, err = _run(["expand", str(path), "--order", "2"], capsys)
    _assert_one_line_error(code, out, err, str(path), ["malformed TOML"])


def test_set_unknown_and_non_numeric(capsys):
    path = pinlocal.model_path("four_bar")
    code, out, err = _run(["expand", path, "--order", "2", "--set", "M=2"], capsys)
    _assert_one_line_error(code, out, err, path, ["--set", "'M'"])
    code, out, err = _run(["expand", path, "--order", "2", "--set", "L=__import__('os')"], capsys)
    _assert_one_line_error(code, out, err, path, ["--set L"])


def test_not_closed_at(capsys):
    path = pinlocal.model_path("generic_four_bar")
    code, out, err = _run(["expand", path, "--order", "2", "--at", "0.1,0.2,0.3,0.4"], capsys)
    _assert_one_line_error(code, out, err, path, ["loop 'L1'", "close"])


# ------------------------------------------------------------------ JSON contract

def _check_poly(poly, nvars, exact, max_degree=None):
    assert isinstance(poly, list)
    for term in poly:
        assert isinstance(term, list) and len(term) == 2
        e, c = term
        assert isinstance(e, list) and len(e) == nvars and all(isinstance(a, int) and a >= 0 for a in e)
        assert isinstance(c, str)
        if exact:
            f = Fraction(c)                       # "p/q" or an integer
            assert f != 0
            assert c == (str(f.numerator) if f.denominator == 1 else f"{f.numerator}/{f.denominator}")
        else:
            v = float(c)
            assert v != 0 and math.isfinite(v)


@pytest.mark.parametrize("model,order", [("four_bar", 3), ("double_watt", 3), ("random_spatial_mixed", 3),
                                         ("slider_crank", 2), ("stewart_gough", 2)])
def test_expand_json_conforms_to_spec(capsys, model, order):
    path = pinlocal.model_path(model)
    code, out, err = _run(["expand", path, "--order", str(order), "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    mech = pinlocal.load(path)
    assert set(doc) == {"model", "joint_names", "variables", "parameters", "exact", "loops"}
    assert doc["model"] == mech.name
    assert doc["joint_names"] == mech.joint_names
    assert doc["variables"] == [f"x{i + 1}" for i in range(mech.n)]
    assert doc["parameters"] == list(mech.parameters)
    assert doc["exact"] is True
    assert len(doc["loops"]) == mech.gamma
    nvars = mech.n + len(mech.parameters)
    for lj, loop in zip(doc["loops"], mech.loops):
        assert set(lj) == {"name", "joints", "terms"}
        assert lj["name"] == loop.name
        assert lj["joints"] == [mech.joints[j].name for j in loop.joints]
        assert [t["degree"] for t in lj["terms"]] == list(range(1, order + 1))
        for t in lj["terms"]:
            assert set(t) == {"degree", "matrix"}
            M = t["matrix"]
            assert len(M) == 4 and all(len(r) == 4 for r in M)
            assert M[3] == [[], [], [], []]
            for row in M:
                for poly in row:
                    _check_poly(poly, nvars, True)
                    for e, _ in poly:
                        # homogeneous of degree k in the joint variables; only the loop's joints occur
                        assert sum(e[:mech.n]) == t["degree"]
                        assert all(e[j] == 0 for j in range(mech.n) if j not in loop.joints)


def test_expand_json_floating_and_parameters(tmp_path, capsys):
    """A float model: exact false, decimal strings; a parametric model: parameter exponents."""
    text = GOOD_JOINTS.replace("axis = [0, 0, 1]\npoint = [4, 3, 0]", "axis = [0.6, 0.8, 0.0]\npoint = [4.5, 3, 0]")
    p = tmp_path / "f.toml"
    p.write_text(text + GOOD_LOOP)
    code, out, err = _run(["expand", str(p), "--order", "2", "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["exact"] is False and doc["parameters"] == []
    for t in doc["loops"][0]["terms"]:
        for row in t["matrix"]:
            for poly in row:
                _check_poly(poly, 3, False)
    code, out, err = _run(["expand", pinlocal.model_path("four_bar"), "--order", "2", "--json"], capsys)
    doc = json.loads(out)
    assert doc["parameters"] == ["L"]
    # T_1[1][3] = -L (x1 + 2 x2 + x3) (seed df4bar): exponents over x1..x4, L
    got = {tuple(e): c for e, c in doc["loops"][0]["terms"][0]["matrix"][1][3]}
    assert got == {(1, 0, 0, 0, 1): "-1", (0, 1, 0, 0, 1): "-2", (0, 0, 1, 0, 1): "-1"}


def _json_term_value(poly, x):
    v = 0.0
    for e, c in poly:
        v += float(Fraction(c)) * float(np.prod([xi ** a for xi, a in zip(x, e)]))
    return v


@pytest.mark.parametrize("model,order", [("random_spatial_mixed", 3), ("double_watt", 4), ("bennett", 3),
                                         ("slider_crank", 4)])
def test_json_terms_reproduce_loop_transform(capsys, model, order):
    """I + T_1(x) + ... + T_K(x) = f_l(q0 + x) + O(|x|^(K+1)): the error shrinks like h^(K+1)."""
    path = pinlocal.model_path(model)
    code, out, err = _run(["expand", path, "--order", str(order), "--json"], capsys)
    assert code == 0
    doc = json.loads(out)
    mech = pinlocal.load(path)
    rng = np.random.default_rng(0)
    d = rng.normal(size=mech.n)
    d /= np.linalg.norm(d)
    for l, lj in enumerate(doc["loops"]):
        errs = []
        for h in (0.02, 0.01, 0.005):
            x = h * d
            S = np.eye(4)
            for t in lj["terms"]:
                S = S + np.array([[_json_term_value(p, x) for p in row] for row in t["matrix"]])
            errs.append(np.max(np.abs(mech.loop_transform(l, x) - S)))
        ratios = [errs[i] / errs[i + 1] for i in range(2) if errs[i + 1] > 1e-14]
        assert errs[-1] < 1e-6
        assert all(r > 2 ** (order + 1) / 1.6 for r in ratios), (l, errs)


def test_text_and_latex_output(capsys):
    path = pinlocal.model_path("four_bar")
    code, out, err = _run(["expand", path, "--order", "2"], capsys)
    assert code == 0 and "loop L1" in out and "d f + 1/2 d^2 f" in out
    code, out, err = _run(["expand", path, "--order", "2", "--latex"], capsys)
    assert code == 0 and out.startswith("\\begin{align*}") and "\\end{align*}" in out
