"""Bad input and bounded work (issue 14): every case exits 2 with ONE stderr line naming file and field.

Never exit 1, never a traceback, never unbounded work.  Each test states the input a new user
tried and what the line must name.
"""
from __future__ import annotations

import json
import os
import pty
import subprocess
import sys
import time

import numpy as np
import pytest

import pinlocal
import pinlocal.progress
from pinlocal import budget, validate
from pinlocal.cli import build_parser, main
from pinlocal.errors import ModelError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = os.path.join(ROOT, "models")
FOUR_BAR = os.path.join(MODELS, "four_bar.toml")
GENERIC = os.path.join(MODELS, "generic_four_bar.toml")
DOUBLE_WATT = os.path.join(MODELS, "double_watt.toml")
ENV = dict(os.environ, PYTHONPATH=ROOT)


def _run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _one_line(code, out, err, *needles):
    assert code == 2, (code, err)
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1 and lines[0].strip(), err
    assert "Traceback" not in err and "internal error" not in err and "Warning" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


# ----------------------------------------------------------------- --at, model numbers

@pytest.mark.parametrize("command", [["analyze"], ["expand", "--order", "2"], ["minors", "--k", "2", "--order", "1"]])
@pytest.mark.parametrize("at", ["nan,0,0,0", "inf,0,0,0", "0,-inf,0,0", "1e308,0,0,0", "-1e301,0,0,0"])
def test_at_must_be_finite_and_bounded(capsys, command, at):
    code, out, err = _run([command[0], GENERIC, f"--at={at}"] + command[1:], capsys)
    _one_line(code, out, err, "generic_four_bar.toml", "--at", "value")


GOOD = """
[[joint]]
name = "a"
axis = [0, 0, 1]
point = [0, 0, 0]
[[joint]]
name = "b"
axis = [0, 0, 1]
point = {pb}
[[joint]]
name = "c"
axis = {ac}
point = [4, 3, 0]
[[loop]]
name = "L"
joints = ["a", "b", "c"]
"""


def _toml(tmp_path, pb="[1, 2, 0]", ac="[0, 0, 1]", name="m.toml"):
    p = tmp_path / name
    p.write_text(GOOD.format(pb=pb, ac=ac))
    return str(p)


@pytest.mark.parametrize("pb, needle", [
    ("[nan, 2, 0]", "finite"), ("[inf, 2, 0]", "finite"), ("[-inf, 2, 0]", "finite"),
    ("[1e308, 2, 0]", "1e+300"), ('["1e308", 2, 0]', "1e+300"), ('["1e200*1e200", 2, 0]', "1e+300"),
    ("[1" + "0" * 301 + ", 2, 0]", "1e+300"),
    ('["-1/0.0", 2, 0]', "division by zero"), ('["1/(0.5-0.5)", 2, 0]', "division by zero"),
])
def test_model_numbers_finite_bounded(tmp_path, capsys, pb, needle):
    path = _toml(tmp_path, pb=pb)
    for argv in (["analyze", path], ["expand", path, "--order", "1"]):
        code, out, err = _run(argv, capsys)
        _one_line(code, out, err, "m.toml", "joint 'b'", "point[0]", needle)


def test_largest_allowed_coordinate_is_accepted(tmp_path):
    """The bound is on magnitude, not on the unit: 1e300 itself loads."""
    m = pinlocal.load(_toml(tmp_path, pb="[1e300, 0, 0]"))
    assert m.screw_array()[1, 4] == pytest.approx(-1e300)


@pytest.mark.parametrize("scale", ["1e150", "4e299"])
def test_huge_models_analyse_like_the_unit_model_or_are_refused(tmp_path, capsys, scale):
    """A flat triangle drawn at 1e150 / 4e299: every command answers (as at scale 1) or refuses in one line."""
    text = open(os.path.join(MODELS, "flat_triangle.toml"), encoding="utf-8").read()
    p = tmp_path / "tri.toml"
    p.write_text(text.replace("point = [1, 0, 0]", f"point = [{scale}, 0, 0]")
                 .replace("point = [2, 0, 0]", f"point = [{2 * float(scale)!r}, 0, 0]"))
    code, out, err = _run(["analyze", str(p), "--json"], capsys)
    assert code == 0 and json.loads(out)["type"] == "isolated", err
    for argv in (["expand", str(p), "--order", "2"], ["check", str(p)], ["minors", str(p), "--k", "2", "--order", "1"],
                 ["minors", str(p), "--k", "3", "--order", "1"]):
        code, out, err = _run(argv, capsys)
        assert code in (0, 2) and "Traceback" not in err and "Warning" not in err and "internal" not in err, (argv, err)
        if code == 2:
            _one_line(code, out, err, "tri.toml", "--k")


# ----------------------------------------------------------------- --tol

@pytest.mark.parametrize("tol", ["0", "-1", "nan", "10", "1", "inf"])
@pytest.mark.parametrize("command", [["analyze"], ["minors", "--k", "2", "--order", "1"], ["expand", "--order", "1"]])
def test_tol_outside_open_unit_interval_is_refused(capsys, tol, command):
    code, out, err = _run([command[0], FOUR_BAR, f"--tol={tol}"] + command[1:], capsys)
    _one_line(code, out, err, "four_bar.toml", "--tol", "0 < tol < 1")


def test_valid_tol_leaves_an_exact_result_unchanged(capsys):
    code, ref, _ = _run(["analyze", FOUR_BAR, "--json"], capsys)
    code2, other, _ = _run(["analyze", FOUR_BAR, "--json", "--tol", "1e-3"], capsys)
    ref, other = json.loads(ref), json.loads(other)
    ref.pop("tolerances", None), other.pop("tolerances", None)      # the reported tolerance itself differs
    assert code == code2 == 0 and ref == other


# ----------------------------------------------------------------- orders, minors, steps

@pytest.mark.parametrize("argv", [
    ["analyze", FOUR_BAR, "--order", "1000"],
    ["analyze", FOUR_BAR, "--order", str(validate.MAX_ORDER + 1)],
    ["expand", FOUR_BAR, "--order", "1000"],
    ["minors", FOUR_BAR, "--k", "3", "--order", "1000"],
    ["plot", FOUR_BAR, "--vars", "x1,x2", "--order", "1000", "--out", "never.png"],
    ["show", FOUR_BAR, "--order", "1000", "--html", "never.html"],
    ["expand", FOUR_BAR, "--order", "0"],
])
def test_order_above_documented_maximum_is_refused_at_once(capsys, monkeypatch, argv, tmp_path):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(pinlocal.io, "load", _must_not_load)
    code, out, err = _run(argv, capsys)
    _one_line(code, out, err, "four_bar.toml", "--order", str(validate.MAX_ORDER))
    assert os.listdir(tmp_path) == []


def test_maximum_order_is_documented():
    readme = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    assert f"at most {validate.MAX_ORDER}" in readme
    helps = {c: _help(c) for c in ("analyze", "expand", "minors", "plot", "show")}
    for c, text in helps.items():
        assert f"1..{validate.MAX_ORDER}" in text, c


def test_order_at_the_maximum_is_accepted():
    assert validate.order(validate.MAX_ORDER) == validate.MAX_ORDER


def _must_not_load(*args, **kwargs):
    raise AssertionError("the model was loaded although the command line was invalid")


@pytest.mark.parametrize("k", ["999", "5", "0", "-1"])
def test_minor_size_beyond_the_jacobian_is_refused(capsys, k):
    # four_bar: J is 6 x 4, so k-minors exist for 1 <= k <= 4 only (C(6,k) C(4,k) = 0 beyond)
    code, out, err = _run(["minors", FOUR_BAR, f"--k={k}", "--order", "1"], capsys)
    _one_line(code, out, err, "four_bar.toml", "--k")


def test_largest_minor_size_is_accepted(capsys):
    code, out, err = _run(["minors", FOUR_BAR, "--k", "4", "--order", "1", "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["k"] == 4 and doc["minors"] == 15   # C(6,4) C(4,4)


@pytest.mark.parametrize("argv, flag", [
    (["show", FOUR_BAR, "--steps", "0", "--html", "x.html"], "--steps"),
    (["show", FOUR_BAR, "--steps", "-3", "--html", "x.html"], "--steps"),
    (["show", FOUR_BAR, "--step", "0", "--html", "x.html"], "--step"),
    (["show", FOUR_BAR, "--step", "nan", "--html", "x.html"], "--step"),
    (["plot", FOUR_BAR, "--vars", "x1,x2", "--window", "-1", "--out", "x.png"], "--window"),
    (["check", FOUR_BAR, "--samples", "-1"], "--samples"),
    (["analyze", FOUR_BAR, "--max-seconds", "0"], "--max-seconds"),
    (["analyze", FOUR_BAR, "--max-seconds", "nan"], "--max-seconds"),
])
def test_counts_and_sizes_are_refused_before_loading(capsys, monkeypatch, tmp_path, argv, flag):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(pinlocal.io, "load", _must_not_load)
    code, out, err = _run(argv, capsys)
    _one_line(code, out, err, "four_bar.toml", flag)
    assert os.listdir(tmp_path) == []


# ----------------------------------------------------------------- output paths

@pytest.mark.parametrize("argv, flag", [
    (["plot", DOUBLE_WATT, "--vars", "x1,x5", "--out", "/proc/x.png"], "--out"),
    (["plot", DOUBLE_WATT, "--vars", "x1,x5", "--out", "{tmp}/missing/x.png"], "--out"),
    (["plot", DOUBLE_WATT, "--vars", "x1,x5", "--out", "{tmp}"], "--out"),
    (["show", DOUBLE_WATT, "--html", "/proc/x.html"], "--html"),
    (["show", DOUBLE_WATT, "--html", "{tmp}/missing/x.html"], "--html"),
])
def test_output_paths_are_validated_before_computing(capsys, monkeypatch, tmp_path, argv, flag):
    monkeypatch.setattr(pinlocal.io, "load", _must_not_load)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    code, out, err = _run(argv, capsys)
    _one_line(code, out, err, flag)
    assert not (tmp_path / "missing").exists()


def test_check_output_path_leaves_no_probe_and_keeps_existing_files(tmp_path):
    new = tmp_path / "fig.png"
    assert validate.check_output_path(str(new), "--out") == str(new)
    assert not new.exists()
    old = tmp_path / "old.png"
    old.write_bytes(b"keep")
    validate.check_output_path(str(old), "--out")
    assert old.read_bytes() == b"keep"


def test_plot_into_missing_folder_subprocess_is_fast_and_one_line(tmp_path):
    """Through the console entry point: refused before the ~8 s of tracing, one line, no warnings."""
    r = subprocess.run([sys.executable, "-m", "pinlocal.cli", "plot", DOUBLE_WATT, "--vars", "x1,x5",
                        "--out", str(tmp_path / "no" / "x.png")], capture_output=True, text=True, env=ENV,
                       timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "--out" in r.stderr


# ----------------------------------------------------------------- robots

URDF = """<?xml version="1.0"?>
<robot name="tri">
  <link name="ground"/><link name="a"/><link name="b"/><link name="c"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="ground"/><child link="a"/>
    <origin xyz="{o1}"/><axis xyz="{ax1}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 1 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="tipj" type="fixed"><parent link="c"/><child link="tip"/><origin xyz="-1 -1 0"/></joint>
  {extra}
</robot>
"""


PENDANT = """<link name="d"/><joint name="jx" type="revolute"><parent link="a"/><child link="d"/>
    <origin xyz="0 0 1"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"""


def _urdf(tmp_path, ax1="0 0 1", o1="0 0 0", closures="[['ground', 'tip']]", extra=""):
    u = tmp_path / "robot.urdf"
    u.write_text(URDF.format(ax1=ax1, o1=o1, extra=extra))
    (tmp_path / "robot.yaml").write_text(f"closed_loop: {closures}\ntype: {['3d'] if closures != '[]' else []}\n"
                                         "name_mot: ['j1']\n")
    return str(u)


def test_good_urdf_passes(tmp_path, capsys):
    code, out, err = _run(["analyze", _urdf(tmp_path), "--json"], capsys)
    assert code == 0 and err == ""


@pytest.mark.parametrize("command", [["analyze"], ["check"], ["expand", "--order", "1"]])
@pytest.mark.parametrize("kw, needles", [
    (dict(ax1="0 0 0"), ["joint 'j1'", "axis", "zero axis"]),
    (dict(ax1="nan 0 1"), ["joint 'j1'", "axis", "finite"]),
    (dict(o1="1e308 0 0"), ["joint 'j1'", "origin", "1e+300"]),
    (dict(ax1="0 0"), ["joint 'j1'", "axis", "3 numbers"]),
    (dict(closures="[]"), ["robot.yaml", "closed_loop", "at least one loop"]),
])
def test_bad_urdf_numbers_and_axes(tmp_path, capsys, command, kw, needles):
    path = _urdf(tmp_path, **kw)
    code, out, err = _run([command[0], path] + command[1:], capsys)
    _one_line(code, out, err, *needles)
    if "closures" not in kw:
        assert "robot.urdf" in err


def test_urdf_axis_not_unit_is_normalised_like_urdf_parsers(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a = pinlocal.load(_urdf(tmp_path / "a", ax1="0 0 2"))
    b = pinlocal.load(_urdf(tmp_path / "b", ax1="0 0 1"))
    assert np.allclose(a.screw_array(), b.screw_array())


MJCF = """<mujoco model="bennett">
  <worldbody>
    <body name="base">
      <body name="l1" pos="0 0 0" quat="0.939372712847379 0.0 0.0 0.3428978074554513">
        <joint name="1" type="hinge" axis="{axis}" pos="0 0 0"/>
        <body name="l2" pos="{pos}" quat="0.08430287016748222 0.048672284784653956 -0.49762536982537525 0.8619124236728025">
          <joint name="2" type="hinge" axis="0 0 1" pos="0 0 0"/>
          <body name="l3" pos="1.1547005383792515 0.0 -6.243393609919855e-18" quat="0.6642368153159851 0.6642368153159852 0.24246536490574874 -0.24246536490574877">
            <joint name="3" type="hinge" axis="0 0 1" pos="0 0 0"/>
            <body name="l4" pos="0.9999999999999998 0.0 0.0" quat="-0.08430287016748232 -0.04867228478465398 -0.4976253698253753 0.8619124236728025">
              <joint name="4" type="hinge" axis="0 0 1" pos="0 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  {equality}
</mujoco>
"""


def _mjcf(tmp_path, axis="0 0 1", pos="1.0 0 0.0", equality='<equality><weld name="closure" body1="l4"/></equality>'):
    p = tmp_path / "m.xml"
    p.write_text(MJCF.format(axis=axis, pos=pos, equality=equality))
    return str(p)


def test_good_mjcf_passes(tmp_path, capsys):
    code, out, err = _run(["analyze", _mjcf(tmp_path), "--json"], capsys)
    assert code == 0 and err == "" and json.loads(out)["loops"] == 1


@pytest.mark.parametrize("kw, needles", [
    (dict(axis="0 0 0"), ["joint '1'", "axis", "zero axis"]),
    (dict(pos="nan 0 0"), ["l2", "pos", "finite"]),
    (dict(pos="1e308 0 0"), ["l2", "pos", "1e+300"]),
    (dict(equality=""), ["<connect> or <weld>", "at least one loop"]),
])
def test_bad_mjcf(tmp_path, capsys, kw, needles):
    code, out, err = _run(["analyze", _mjcf(tmp_path, **kw)], capsys)
    _one_line(code, out, err, "m.xml", *needles)


# ----------------------------------------------------------------- one rule for loops

def test_model_without_any_loop_is_refused_in_every_format(tmp_path, capsys):
    toml = tmp_path / "t.toml"
    toml.write_text('[[joint]]\nname = "a"\naxis = [0, 0, 1]\npoint = [0, 0, 0]\nbodies = ["ground", "x"]\n')
    for path in (str(toml), _mjcf(tmp_path, equality=""), _urdf(tmp_path, closures="[]")):
        code, out, err = _run(["analyze", path], capsys)
        _one_line(code, out, err, "loop")


def test_joint_in_no_loop_is_a_free_serial_joint_in_every_format(tmp_path, capsys):
    """TOML and robots follow one rule: kept as a variable (+1 DOF) and named in a note."""
    base = pinlocal.analyze(pinlocal.load(GENERIC))
    text = open(GENERIC, encoding="utf-8").read()
    extra = tmp_path / "with_free.toml"
    extra.write_text(text + '\n[[joint]]\nname = "free"\naxis = [0, 0, 1]\npoint = [9, 9, 0]\n')
    a = pinlocal.analyze(pinlocal.load(str(extra)))
    assert a.local_dof == base.local_dof + 1 and a.differential_dof == base.differential_dof + 1
    assert any("'free'" in n or "free lie in no loop" in n for n in a.notes), a.notes
    code, out, err = _run(["analyze", str(extra)], capsys)
    assert code == 0 and "note: joint(s) free lie in no loop" in out
    # a robot with a pendant joint outside its loop: the same rule (kept, +1, noted)
    (tmp_path / "plain").mkdir()
    (tmp_path / "pendant").mkdir()
    plain = pinlocal.analyze(pinlocal.load(_urdf(tmp_path / "plain")))
    robot = pinlocal.load(_urdf(tmp_path / "pendant", extra=PENDANT))
    assert validate.free_joints(robot) == ["jx"]
    r = pinlocal.analyze(robot)
    assert r.local_dof == plain.local_dof + 1 and any("jx" in n for n in r.notes)


# ----------------------------------------------------------------- float axes and screws

def test_float_prismatic_screw_is_accepted(tmp_path):
    m = pinlocal.load(_prismatic_float(tmp_path))
    assert m.joints[0].type == "prismatic"
    assert np.allclose(m.screw_array()[0], [0, 0, 0, 1, 0, 0])


def _prismatic_float(tmp_path):
    p = tmp_path / "slider.toml"
    p.write_text('[[joint]]\nname = "s"\ntype = "prismatic"\nscrew = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]\n'
                 '[[joint]]\nname = "r"\naxis = [0, 0, 1]\npoint = [0, 0, 0]\n'
                 '[[loop]]\njoints = ["s", "r"]\n')
    return str(p)


def test_float_prismatic_screw_analysis_matches_exact(tmp_path):
    """slider_crank with every screw written as floats gives the exact model's analysis."""
    exact = pinlocal.load(os.path.join(MODELS, "slider_crank.toml")).substituted()
    lines = []
    for j in exact.joints:
        screw = ", ".join(f"{float(e)!r}" for e in j.screw)
        lines.append(f'[[joint]]\nname = "{j.name}"\ntype = "{j.type}"\nscrew = [{screw}]\n')
    lines.append("[[loop]]\njoints = [" + ", ".join(
        f'"{"-" if s < 0 else ""}{exact.joints[i].name}"' for i, s in zip(exact.loops[0].joints, exact.loops[0].signs))
        + "]\n")
    p = tmp_path / "floats.toml"
    p.write_text("\n".join(lines))
    f = pinlocal.analyze(pinlocal.load(str(p)))
    e = pinlocal.analyze(exact)
    assert not f.exact and e.exact
    assert (f.rank, f.local_dof, f.type) == (e.rank, e.local_dof, e.type)


@pytest.mark.parametrize("axis", ["[0.0, 0.0, 0.9999999999995]", "[0.6, 0.8000004, 0.0]",
                                  "[0.70710678, 0.70710678, 0.0]"])
def test_float_axis_within_tolerance_is_normalised(tmp_path, axis):
    m = pinlocal.load(_toml(tmp_path, ac=axis))
    w = m.screw_array()[2, :3]
    assert abs(np.linalg.norm(w) - 1.0) < 1e-15
    given = np.array(json.loads(axis))
    assert np.allclose(w, given / np.linalg.norm(given), atol=1e-15)
    # and the analysis says so (a note, not a silent change)
    notes = pinlocal.analyze(m).notes
    assert any("joint 'c'.axis: floating axis normalised" in n and "1e-06" in n for n in notes), notes


def test_unit_float_axis_gets_no_normalisation_note(tmp_path):
    m = pinlocal.load(_toml(tmp_path, ac="[0.0, 0.0, 1.0]"))
    assert not any("normalised" in n for n in pinlocal.analyze(m).notes)


@pytest.mark.parametrize("axis, needles", [
    ("[0.6, 0.8, 0.01]", ["not a unit vector", "normalised only within"]),
    ("[0.0, 0.0, 0.999]", ["not a unit vector", "normalised only within"]),
    ("[0.0, 0.0, 0.0]", ["zero axis"]),
    ("[1, 1, 0]", ["not a unit vector", "exact input cannot be normalised"]),
    ('["1/2", 0, 0]', ["not a unit vector", "exact input cannot be normalised"]),
])
def test_axis_beyond_tolerance_or_exact_non_unit_is_refused(tmp_path, capsys, axis, needles):
    code, out, err = _run(["analyze", _toml(tmp_path, ac=axis)], capsys)
    _one_line(code, out, err, "m.toml", "joint 'c'", "axis", *needles)


def test_axis_tolerance_is_documented():
    from pinlocal.io.toml_model import AXIS_UNIT_TOL
    readme = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    assert f"{AXIS_UNIT_TOL:g}" in readme and "normalised" in readme


# ----------------------------------------------------------------- names with control characters

def test_control_characters_in_names_are_escaped_in_text(tmp_path, capsys):
    p = tmp_path / "names.toml"
    p.write_text(open(GENERIC, encoding="utf-8").read())
    m = pinlocal.load(str(p))
    bad = "knee\nleft\t\x1b[31m"
    first = m.joint_names[0]
    text = open(GENERIC, encoding="utf-8").read().replace(f'name = "{first}"', 'name = "knee\\nleft\\t\\u001b[31m"', 1)
    text = text.replace(f'"{first}"', '"knee\\nleft\\t\\u001b[31m"')
    p.write_text(text)
    assert pinlocal.load(str(p)).joint_names[0] == bad
    for argv in (["analyze", str(p)], ["expand", str(p), "--order", "1"], ["minors", str(p), "--k", "2", "--order", "1"]):
        code, out, err = _run(argv, capsys)
        assert code == 0, err
        assert "\x1b" not in out and "\t" not in out
        assert "knee\\nleft\\t\\x1b[31m" in out
        assert not any(line.startswith("left") for line in out.splitlines())
    code, out, err = _run(["analyze", str(p), "--json"], capsys)
    assert json.loads(out)["joint_names"][0] == bad          # JSON keeps the name as it is


def test_control_characters_in_error_messages_are_escaped(tmp_path, capsys):
    p = tmp_path / "m.toml"
    p.write_text(GOOD.format(pb="[1, 2, 0]", ac="[0, 0, 1]").replace('joints = ["a", "b", "c"]',
                                                                     'joints = ["a", "b", "zz\\nyy"]'))
    code, out, err = _run(["analyze", str(p)], capsys)
    _one_line(code, out, err, "m.toml", "zz\\nyy")


# ----------------------------------------------------------------- --help

def _help(command):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices[command].format_help()


def test_help_of_every_command_does_not_cite_the_spec():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert len(sub.choices) >= 6
    assert "SPEC" not in parser.format_help()
    for name, p in sub.choices.items():
        text = p.format_help()
        assert "SPEC" not in text, name
        assert "--max-seconds" in text, name
    r = subprocess.run([sys.executable, "-m", "pinlocal.cli", "--help"], capture_output=True, text=True,
                       env=ENV, timeout=60)
    assert r.returncode == 0 and "SPEC" not in r.stdout


# ----------------------------------------------------------------- bounded work

SLOW = ["analyze", DOUBLE_WATT, "--order", "32"]   # ~20 s unlimited (Newton reduction: order 24 takes ~4 s)


def _read_all(fd):
    data = b""
    while True:
        try:
            chunk = os.read(fd, 65536)
        except OSError:
            break
        if not chunk:
            break
        data += chunk
    return data.decode("utf-8", "replace")


def test_max_seconds_stops_a_long_run_with_one_clear_line():
    start = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "pinlocal.cli"] + SLOW + ["--max-seconds", "2"],
                       capture_output=True, text=True, env=ENV, timeout=300)
    elapsed = time.monotonic() - start
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr             # not a terminal: no progress output at all
    assert "--max-seconds 2 exceeded" in lines[0] and "double_watt.toml" in lines[0] and "order 32" in lines[0]
    assert elapsed < 120                          # cooperative stop, not the minutes of the full order


def test_progress_is_shown_on_a_terminal_only():
    master, slave = pty.openpty()
    try:
        p = subprocess.Popen([sys.executable, "-m", "pinlocal.cli"] + SLOW + ["--max-seconds", "3"],
                             stdout=subprocess.PIPE, stderr=slave, env=dict(ENV, PINLOCAL_PROGRESS="1"))
        os.close(slave)
        slave = None
        p.wait(timeout=300)
        err = _read_all(master)
    finally:
        os.close(master)
        if slave is not None:
            os.close(slave)
    assert p.returncode == 2
    assert "\r" in err and "order 32" in err and "s / 3s" in err      # the status line was drawn
    assert "exceeded" in err.strip().splitlines()[-1]


def test_time_limit_is_cooperative_and_leaves_no_state_behind():
    m = pinlocal.load(DOUBLE_WATT)
    with pytest.raises(budget.TimeLimitExceeded, match="exceeded"):
        with budget.time_limit(1e-9, "analyze"):
            pinlocal.analyze(m)
    with pytest.raises(budget.TimeLimitExceeded, match="3-minors"):
        with budget.time_limit(1e-9, "minors"):
            list(pinlocal.progress.progress(range(3), desc="3-minors"))
    # nothing global was left behind: the next runs are unlimited and give the seed's answer
    budget.checkpoint("after", 1)
    a = pinlocal.analyze(m)
    assert (a.rank, a.local_dof, a.type) == (8, 1, "cusp")
    d = pinlocal.minor_differentials(pinlocal.load(FOUR_BAR), 3, 2)
    assert d.formed == 4


def test_minors_loop_honours_the_time_limit():
    with pytest.raises(budget.TimeLimitExceeded):
        with budget.time_limit(1e-9, "minors"):
            pinlocal.minor_differentials(pinlocal.load(FOUR_BAR), 3, 3)


# ----------------------------------------------------------------- the shipped robot

def test_shipped_five_bar_robot_matches_its_hand_derived_geometry():
    """models/five_bar_robot: joints at (0,0), (0,1), (0.5,1.75), (1,0), (1,1), axes z; one 6d loop."""
    m = pinlocal.load(os.path.join(MODELS, "five_bar_robot", "robot.urdf"))
    assert m.joint_names == ["mot1", "elbow1", "tip", "mot2", "elbow2"] and m.actuated == ("mot1", "mot2")
    points = {"mot1": (0, 0), "elbow1": (0, 1), "tip": (0.5, 1.75), "mot2": (1, 0), "elbow2": (1, 1)}
    for name, (x, y) in points.items():
        # revolute about z through (x, y, 0): Y = (0, 0, 1; p x e) = (0, 0, 1, y, -x, 0)
        assert np.allclose(m.screw_array()[m.joint_index(name)], [0, 0, 1, y, -x, 0]), name
    assert m.exact and m.gamma == 1 and m.closure_residual() == 0
    a = pinlocal.analyze(m, inputs=["mot1", "mot2"])
    # planar 5R loop: rank 3, two DOF; neither leg stretched nor the distal links collinear: regular
    assert (a.rank, a.max_rank, a.local_dof, a.type) == (3, 3, 2, "regular")
    assert a.actuation.type_II is False


def test_control_characters_escaped_in_actuation_and_scan_text(tmp_path, capsys):
    text = open(os.path.join(MODELS, "slider_crank.toml"), encoding="utf-8").read()
    text = (text.replace('name = "A"', 'name = "A\\nX"\nactuated = true', 1)
            .replace('["ground", "slider"]', '["ground", "sl\\tider"]').replace('["rod", "slider"]', '["rod", "sl\\tider"]'))
    p = tmp_path / "names.toml"
    p.write_text(text)
    for argv in (["analyze", str(p), "--outputs", "sl\tider"], ["scan", str(p), "--sweep", "P=0:1:5"],
                 ["check", str(p)]):
        code, out, err = _run(argv, capsys)
        assert code == 0, err
        assert "\t" not in out and not any(line.startswith("X") for line in out.splitlines()), out
    code, out, err = _run(["analyze", str(p), "--outputs", "sl\tider"], capsys)
    assert "inputs A\\nX; outputs sl\\tider" in out


@pytest.mark.parametrize("argv", [
    ["scan", os.path.join(MODELS, "slider_crank.toml"), "--sweep", "A=0:1e100:5"],
    ["scan", os.path.join(MODELS, "slider_crank.toml"), "--sweep", "P=-1e300:0:5"],
    ["analyze", FOUR_BAR, "--at=1e7,0,0,0"],
])
def test_joint_values_beyond_a_million_model_sizes_are_refused(capsys, argv):
    # before: overflow warnings and exit 1 (scan), or an analysis at a meaningless angle
    code, out, err = _run(argv, capsys)
    _one_line(code, out, err, os.path.basename(argv[1]), "million")


def test_path_file_values_are_bounded(tmp_path, capsys):
    csv = tmp_path / "p.csv"
    csv.write_text("A,B\n0,0\n1e200,0\n")
    code, out, err = _run(["scan", os.path.join(MODELS, "slider_crank.toml"), "--path", str(csv)], capsys)
    _one_line(code, out, err, "p.csv", "million")
