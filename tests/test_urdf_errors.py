"""Bad robot input through the command line: exit 2 and one clear line naming file and field."""
from __future__ import annotations

import os

import pytest

from pinlocal.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = os.path.join(ROOT, "models")

URDF = """<?xml version="1.0"?>
<robot name="bad">
  <link name="ground"/><link name="a"/><link name="b"/><link name="c"/><link name="tip"/>
  <joint name="j1" type="{t1}"><parent link="ground"/><child link="a"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 1 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="tipj" type="fixed"><parent link="c"/><child link="tip"/><origin xyz="{tip}"/></joint>
</robot>
"""
YAML = "closed_loop: [['{a}', '{b}']]\ntype: ['{kind}']\nname_mot: ['j1']\n"


def _write(tmp_path, t1="revolute", tip="-1 -1 0", a="ground", b="tip", kind="3d", extra=""):
    u = tmp_path / "robot.urdf"
    u.write_text(URDF.format(t1=t1, tip=tip))
    (tmp_path / "robot.yaml").write_text(YAML.format(a=a, b=b, kind=kind) + extra)
    return str(u)


def _run(argv, capsys):
    code = main(argv)
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    return code, lines


def test_good_model_passes(tmp_path, capsys):
    # the RRR chain with its end point pinned (3d) where it is at q = 0: a closed loop
    code, lines = _run(["expand", _write(tmp_path), "--order", "1"], capsys)
    assert code == 0 and lines == []


@pytest.mark.parametrize("case, needle", [
    (dict(b="nowhere"), "frame 'nowhere'"),
    (dict(a="c", b="tip"), "same body"),
    (dict(t1="floating"), "joint 'j1' has unsupported type floating"),
    (dict(t1="planar"), "joint 'j1' has unsupported type planar"),
    (dict(kind="4d"), "type[0] '4d'"),
    (dict(extra="joint_name: ['j2']\njoint_type: ['HELIX']\n"), "joint_type 'HELIX'"),
    (dict(extra="joint_name: ['nope']\njoint_type: ['FIXED']\n"), "joint_name 'nope'"),
])
def test_bad_urdf_input_is_one_line(tmp_path, capsys, case, needle):
    path = _write(tmp_path, **case)
    code, lines = _run(["expand", path, "--order", "1"], capsys)
    assert code == 2
    assert len(lines) == 1, lines
    assert needle in lines[0]
    assert "robot.urdf" in lines[0] or "robot.yaml" in lines[0]
    assert "Traceback" not in lines[0]


def test_bad_name_mot(tmp_path, capsys):
    path = _write(tmp_path)
    (tmp_path / "robot.yaml").write_text("closed_loop: [['ground', 'tip']]\ntype: ['3d']\nname_mot: ['motor']\n")
    code, lines = _run(["expand", path, "--order", "1"], capsys)
    assert code == 2 and len(lines) == 1 and "name_mot 'motor'" in lines[0] and "robot.yaml" in lines[0]


def test_missing_sidecar(tmp_path, capsys):
    u = tmp_path / "arm.urdf"
    u.write_text(URDF.format(t1="revolute", tip="-1 0 0"))
    code, lines = _run(["expand", str(u), "--order", "1"], capsys)
    assert code == 2 and len(lines) == 1 and "no closure YAML" in lines[0] and "arm.urdf" in lines[0]


def test_malformed_yaml(tmp_path, capsys):
    path = _write(tmp_path)
    (tmp_path / "robot.yaml").write_text("closed_loop: [['ground', 'tip'\n")
    code, lines = _run(["expand", path, "--order", "1"], capsys)
    assert code == 2 and len(lines) == 1 and "invalid YAML" in lines[0]
    (tmp_path / "robot.yaml").write_text("closed_loop: [['ground']]\n")
    code, lines = _run(["expand", path, "--order", "1"], capsys)
    assert code == 2 and len(lines) == 1 and "closed_loop" in lines[0]


def test_not_closed_without_assemble(tmp_path, capsys):
    path = _write(tmp_path, tip="-0.5 0 0")      # the pinned point is off the chain's end at q = 0
    code, lines = _run(["expand", path, "--order", "1"], capsys)
    assert code == 2 and len(lines) == 1 and "does not close" in lines[0]
    # ... but it can be assembled (the point (0.5, 1) is reachable)
    code, lines = _run(["expand", path, "--order", "1", "--assemble"], capsys)
    assert code == 0 and lines == []


def test_model_that_cannot_be_assembled(tmp_path, capsys):
    path = _write(tmp_path, tip="-1 -1 3")       # pinned 3 above the plane the chain moves in
    code, lines = _run(["expand", path, "--order", "1", "--assemble"], capsys)
    assert code == 2 and len(lines) == 1
    assert "cannot assemble" in lines[0] and "robot.urdf" in lines[0]


def test_mjcf_errors(tmp_path, capsys):
    two = tmp_path / "two.xml"
    two.write_text('<mujoco><worldbody><body name="a"><joint name="j" type="hinge"/></body>'
                   '<body name="b"><joint name="k" type="hinge"/></body></worldbody></mujoco>')
    code, lines = _run(["expand", str(two), "--order", "1"], capsys)
    assert code == 2 and len(lines) == 1 and "2 top-level bodies" in lines[0]
    free = tmp_path / "free.xml"
    free.write_text('<mujoco><worldbody><body name="a"><freejoint name="fj"/></body></worldbody></mujoco>')
    code, lines = _run(["expand", str(free), "--order", "1"], capsys)
    assert code == 2 and len(lines) == 1 and "floating" in lines[0] and "free.xml" in lines[0]
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody>")
    code, lines = _run(["expand", str(bad), "--order", "1"], capsys)
    assert code == 2 and len(lines) == 1 and "invalid XML" in lines[0]


def test_check_exit_status(capsys):
    """check exits 0 within tolerance and 1 above it (a tolerance no floating computation meets)."""
    path = os.path.join(MODELS, "rssr.urdf")
    assert main(["check", path, "--samples", "3"]) == 0
    assert "OK" in capsys.readouterr().out
    assert main(["check", path, "--samples", "3", "--tol", "1e-300"]) == 1
    assert "FAILED" in capsys.readouterr().out


@pytest.mark.parametrize("edit, needle", [
    (lambda s: s.replace('<link name="tip"/>', '<link name="tip"/><link name="orphan"/>'), "Two root links"),
    (lambda s: s.replace('<origin xyz="1 0 0"/>', '<origin xyz="1 0 0"/><mimic joint="nojoint"/>'),
     "<mimic joint='nojoint'> is not a joint"),
    (lambda s: s.replace('<child link="b"/>', '<child link="nolink"/>'), "child link 'nolink'"),
    (lambda s: s.replace("<robot", "<robbot").replace("</robot>", "</robbot>"), "not a URDF file"),
    (lambda s: s[:40], "invalid XML"),
])
def test_urdf_parser_failures_are_one_line(tmp_path, capfd, edit, needle):
    """Also what the C++ URDF parser prints on stderr is folded into the one line (capfd: file descriptors)."""
    path = _write(tmp_path)
    with open(path) as fh:
        text = edit(fh.read())
    with open(path, "w") as fh:
        fh.write(text)
    code = main(["expand", path, "--order", "1"])
    err = [ln for ln in capfd.readouterr().err.splitlines() if ln.strip()]
    assert code == 2 and len(err) == 1, err
    assert needle in err[0] and "robot.urdf" in err[0]
