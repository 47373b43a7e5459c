"""pinlocal scan: events along paths against closed-form geometry (slider-crank, change-point 4-bar)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import pinlocal
from pinlocal.cli import main
from pinlocal.scan.api import scan
from pinlocal.scan.tracking import Drive, naive_newton_path
from pinlocal.scan.report import scan_json


def _t_of(value: float, a: float, b: float, N: int) -> float:
    """Path parameter of a drive value on a sweep a..b with N samples."""
    return (value - a) / (b - a) * (N - 1)


@pytest.fixture(scope="module")
def slider_crank():
    return pinlocal.load(pinlocal.model_path("slider_crank"))


@pytest.fixture(scope="module")
def change_point():
    return pinlocal.load(pinlocal.model_path("change_point_four_bar"))


def test_slider_crank_dead_centres_driven_by_crank(slider_crank):
    # crank pin B = sqrt2 (cos(pi/4 + x_A), sin(pi/4 + x_A)) reaches the slider line y = 0 (the dead
    # centres: crank and rod collinear) at x_A = -pi/4 and 3pi/4; with the slider as output the
    # input moves while the output is fixed: type I; J keeps rank 3 (no constraint singularity)
    a, b, N = -math.pi / 2, math.pi, 31
    r = scan(slider_crank, sweep={"A": (a, b, N)}, outputs=["slider"], show_progress=False)
    assert r.completed and r.stopped is None
    expected = [_t_of(-math.pi / 4, a, b, N), _t_of(3 * math.pi / 4, a, b, N)]
    assert [e.kinds for e in r.events] == [("type_I",), ("type_I",)]
    assert np.allclose([e.t for e in r.events], expected, atol=1e-9, rtol=0)
    for e in r.events:
        assert e.analysis["type"] == "regular" and e.analysis["rank"] == 3
        assert slider_crank.closure_residual(e.configuration) < 1e-12
    assert r.trace.residual.max() < 1e-11


def test_slider_crank_driven_by_slider_turns_at_dead_centre(slider_crank):
    # slider position C_x = 3 + x_P is largest (sqrt2 + sqrt5) at the outer dead centre: a turning
    # point of the drive, and (slider = input) the passive part gains a motion: type II
    a, b, N = 0.0, 1.0, 11
    r = scan(slider_crank, sweep={"P": (a, b, N)}, show_progress=False)
    xf = math.sqrt(2) + math.sqrt(5) - 3
    assert not r.completed
    assert r.stopped["t"] == pytest.approx(_t_of(xf, a, b, N), abs=1e-9)
    assert "turning" in r.stopped["reason"]
    (e,) = r.events
    assert set(e.kinds) == {"turning", "type_II"}
    assert e.t == pytest.approx(_t_of(xf, a, b, N), abs=1e-9)
    # crank along the slider line there: B on y = 0
    assert math.sin(math.pi / 4 + e.configuration[0]) == pytest.approx(0.0, abs=1e-9)
    assert len(r.trace.t) == int(math.floor(_t_of(xf, a, b, N))) + 1


def test_change_point_four_bar_bifurcations_at_known_crank_angles(change_point):
    # all four joints collinear at x_A = pi/2 and 3pi/2 (module description); the crank angle does not
    # decide between the parallelogram and the anti-parallelogram branch: stop there and say so
    a, b, N = 0.0, 2 * math.pi, 41
    r = scan(change_point, sweep={"A": (a, b, N)}, show_progress=False)
    assert not r.completed and "--branch" in r.stopped["reason"]
    (e,) = r.events
    assert e.t == pytest.approx(_t_of(math.pi / 2, a, b, N), abs=1e-9)
    assert set(e.kinds) >= {"constraint", "cspace"} and e.analysis["type"] == "bifurcation"
    assert len(e.branches) == 2 and e.chosen is None


@pytest.mark.parametrize("branch, parallelogram", [(1, True), (2, False)])
def test_change_point_four_bar_branch_choice(change_point, branch, parallelogram):
    a, b, N = 0.0, 2 * math.pi, 41
    r = scan(change_point, sweep={"A": (a, b, N)}, branch=(branch, 1), show_progress=False)
    ts = [e.t for e in r.events]
    assert ts == pytest.approx([_t_of(math.pi / 2, a, b, N), _t_of(3 * math.pi / 2, a, b, N)], abs=1e-9)
    assert r.completed
    Q = r.configurations
    after = Q[(r.trace.t > 10.5) & (r.trace.t < 29.5)]
    # parallelogram branch: the coupler stays parallel to the ground (its angle x_A + x_B = 0)
    coupler = np.abs(after[:, 0] + after[:, 1])
    assert (coupler.max() < 1e-9) == parallelogram
    assert parallelogram or coupler.min() > 1e-2


def test_naive_newton_jumps_branch_scan_does_not(change_point):
    # samples 0, pi/2 (the branch point), pi: Newton from the previous sample lands on the
    # anti-parallelogram branch; scan, told to go straight on, stays on the parallelogram branch
    d = Drive.from_table(change_point, ["A"], np.linspace(0, math.pi, 3)[:, None])
    Q, ok = naive_newton_path(change_point, d, np.zeros(4))
    assert ok.all() and abs(Q[-1, 0] + Q[-1, 1]) > 0.1
    r = scan(change_point, sweep={"A": (0, math.pi, 3)}, branch=(1,), show_progress=False)
    assert r.completed
    assert abs(r.configurations[-1, 0] + r.configurations[-1, 1]) < 1e-9


def test_scan_json_document_fields(slider_crank, capsys):
    assert main(["scan", pinlocal.model_path("slider_crank"), "--sweep", "P=0:1:11", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"model", "drive", "samples", "completed", "stopped", "events", "trace"}
    assert doc["drive"] == ["P"] and doc["samples"] == 11 and doc["completed"] is False
    assert set(doc["stopped"]) == {"t", "reason"}
    (e,) = doc["events"]
    assert set(e) == {"t", "drive", "configuration", "kinds", "analysis"}
    assert e["analysis"]["joint_names"] == ["A", "B", "C", "P"] and len(e["configuration"]) == 4
    assert set(doc["trace"]) == {"t", "sigma_min", "sigma_min_passive"}
    assert len(doc["trace"]["t"]) == len(doc["trace"]["sigma_min"]) == len(doc["trace"]["sigma_min_passive"])


def test_result_is_frozen_and_configurations_close(slider_crank):
    r = scan(slider_crank, path={"A": np.linspace(0, 1, 5)}, show_progress=False)
    with pytest.raises(Exception):
        r.completed = False
    assert r.configurations.shape == (5, 4)
    assert np.allclose(r.configurations[:, 0], np.linspace(0, 1, 5))
    assert max(slider_crank.closure_residual(q) for q in r.configurations) < 1e-12
    assert scan_json(r)["completed"] is True


@pytest.mark.parametrize("argv, needle", [
    (["--sweep", "A=0:1"], "NAME=A:B:N"),
    (["--sweep", "A=0:x:3"], "numbers"),
    (["--sweep", "A=0:1:1"], "at least 2"),
    (["--sweep", "Q=0:1:3"], "'Q' is not a joint"),
    ([], "--sweep"),
    (["--sweep", "A=0:1:3", "--plot", "/nonexistent/dir/f.png"], "--plot"),
    (["--sweep", "A=0:1:3", "--html", "/nonexistent/dir/f.html"], "--html"),
    (["--sweep", "A=0:1:3", "--branch", "0"], "--branch"),
    (["--sweep", "A=0:1:3", "--inputs", "Z"], "--inputs"),
])
def test_cli_bad_input_one_line_exit_2(argv, needle, capsys):
    assert main(["scan", pinlocal.model_path("slider_crank")] + argv) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_path_csv_and_its_errors(tmp_path, capsys):
    good = tmp_path / "p.csv"
    good.write_text("A\n0\n0.5\n1.0\n")
    assert main(["scan", pinlocal.model_path("slider_crank"), "--path", str(good), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["samples"] == 3 and doc["completed"]
    for text, needle in [("A\n0\nx\n", "line 3"), ("A,B\n0\n1\n", "line 2"), ("A\n0\n", "at least 2")]:
        bad = tmp_path / "bad.csv"
        bad.write_text(text)
        assert main(["scan", pinlocal.model_path("slider_crank"), "--path", str(bad)]) == 2
        err = capsys.readouterr().err
        assert str(bad) in err and needle in err


def test_plot_and_html_page(change_point, tmp_path, capsys):
    png, page = tmp_path / "s.png", tmp_path / "s.html"
    argv = ["scan", pinlocal.model_path("change_point_four_bar"), "--sweep", "A=0:6.283185307179586:21",
            "--branch", "1,1", "--plot", str(png), "--html", str(page)]
    assert main(argv) == 0
    capsys.readouterr()
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from pinlocal.viz.meshcat_scene import network_references
    text = page.read_text()
    assert not network_references(text)
    assert text.count("pinlocalToggle(") >= 3 and "constraint, cspace" in text   # two events listed
    grid_png = tmp_path / "g.png"
    assert main(["scan", pinlocal.model_path("five_bar_symmetric"), "--sweep", "1=-1:1:4", "--sweep", "5=-1:1:4",
                 "--plot", str(grid_png)]) == 0
    assert grid_png.stat().st_size > 1000


def test_readme_scan_example_and_example_script(monkeypatch, capsys):
    import contextlib
    import io
    import os
    import re
    import runpy
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    text = open(os.path.join(root, "README.md"), encoding="utf-8").read()
    code = re.search(r"```python\n(.*?)```", text.split("## Finding singularities", 1)[1], re.S).group(1)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    lines = out.getvalue().splitlines()
    # the limit: x_P = 1/2 where cos(pi/4 + x_A) = 37 / (28 sqrt2), x_A = -0.1 t (tests/test_scan_limits.py)
    t_lim = (math.acos(37 / (28 * math.sqrt(2))) - math.pi / 4) / -0.1
    assert lines == ["[(-0.785398, ('type_I',)), (2.356194, ('type_I',))]", "True (31, 4)",
                     f"('limit',) {round(t_lim, 9)}"]
    mod = runpy.run_path(os.path.join(root, "examples", "scan_singularities.py"))
    res = mod["run"](None)
    capsys.readouterr()
    assert res["dead_centres"] == pytest.approx([-math.pi / 4, 3 * math.pi / 4], abs=1e-9)
    assert res["bifurcations"] == pytest.approx([math.pi / 2, 3 * math.pi / 2], abs=1e-8)
    assert res["critical_designs"] == pytest.approx([1.0, 3.0], abs=1e-8) and res["grid_curves"] > 0
    assert res["limit"] == pytest.approx(math.acos(37 / (28 * math.sqrt(2))) - math.pi / 4, abs=1e-9)
    assert res["touch"] == pytest.approx(4.37, abs=1e-9)
    assert res["grashof"] == pytest.approx((6 + 4 * math.sqrt(21)) / 15, abs=1e-9)
