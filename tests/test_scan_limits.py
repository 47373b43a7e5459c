"""scan: joint limits as events of kind ``limit`` (the scan stops there), and a singular start.

References are hand-derived on the slider-crank of ``models/slider_crank.toml``: crank pivot A = (0, 0),
crank pin B = sqrt2 (cos theta, sin theta) with theta = pi/4 + x_A, rod |BC| = sqrt5, wrist C on the x axis,
so the slider joint is x_P = B_x + sqrt(5 - B_y^2) - 3.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import pinlocal
from pinlocal.cli import main
from pinlocal.scan.api import scan
from pinlocal.scan.report import scan_json, scan_text

SQ2, SQ5 = math.sqrt(2.0), math.sqrt(5.0)


def _slider(x_a: float) -> float:
    th = math.pi / 4 + x_a
    return SQ2 * math.cos(th) + math.sqrt(5 - 2 * math.sin(th) ** 2) - 3


def _model(tmp_path, limits: dict) -> pinlocal.Mechanism:
    """The shipped slider-crank with ``limits = [lo, hi]`` added to the named joints (TOML)."""
    text = open(pinlocal.model_path("slider_crank")).read()
    blocks = text.split("[[joint]]")
    for name, (lo, hi) in limits.items():
        k = next(i for i, b in enumerate(blocks) if f'name = "{name}"' in b)
        blocks[k] = blocks[k].rstrip("\n") + f"\nlimits = [{lo}, {hi}]\n\n"
    path = tmp_path / "slider_crank_limits.toml"
    path.write_text("[[joint]]".join(blocks))
    return pinlocal.load(str(path))


def test_toml_limits_are_read_and_checked(tmp_path, capsys):
    m = _model(tmp_path, {"P": ("-1", '"1/2"')})
    assert m.limits == (None, None, None, (-1.0, 0.5))
    bad = tmp_path / "bad.toml"
    bad.write_text(open(tmp_path / "slider_crank_limits.toml").read().replace('limits = [-1, "1/2"]',
                                                                               "limits = [1, 0]"))
    assert main(["scan", str(bad), "--sweep", "A=0:-0.6:7"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.toml" in err[0] and "joint 'P'.limits" in err[0]
    bad.write_text(open(tmp_path / "slider_crank_limits.toml").read().replace('limits = [-1, "1/2"]',
                                                                               'limits = ["x1"]'))
    assert main(["scan", str(bad), "--sweep", "A=0:-0.6:7"]) == 2
    assert "joint 'P'.limits" in capsys.readouterr().err


def test_passive_joint_limit_located_on_the_path(tmp_path):
    # x_P = 1/2: sqrt2 cos th + sqrt(5 - 2 sin^2 th) = 7/2  =>  cos th = 37 / (28 sqrt2) (squaring once),
    # on the branch th in (0, pi/4) reached by lowering the crank from x_A = 0 (x_P = 0 there)
    m = _model(tmp_path, {"P": (-1, 0.5)})
    x_star = math.acos(37 / (28 * SQ2)) - math.pi / 4
    assert _slider(x_star) == pytest.approx(0.5, abs=1e-14)
    a, b, N = 0.0, -0.6, 7
    r = scan(m, sweep={"A": (a, b, N)}, show_progress=False)
    t_star = (x_star - a) / (b - a) * (N - 1)
    assert not r.completed
    (e,) = r.events
    assert e.kinds == ("limit",) and e.monitor == "limit"
    assert e.t == pytest.approx(t_star, abs=1e-9) and r.stopped["t"] == pytest.approx(t_star, abs=1e-9)
    assert e.configuration[3] == pytest.approx(0.5, abs=1e-12)
    assert m.closure_residual(e.configuration) < 1e-12
    assert "joint limit" in r.stopped["reason"] and "'P'" in r.stopped["reason"]
    assert "upper" in r.stopped["reason"]
    # the samples before the limit only; every one inside the range
    assert list(r.trace.t) == [float(k) for k in range(int(math.floor(t_star)) + 1)]
    assert np.all(r.trace.q[:, 3] < 0.5)
    assert any("on a joint limit" in n for n in e.analysis["notes"])
    doc = scan_json(r)
    assert doc["events"][0]["kinds"] == ["limit"] and doc["stopped"]["reason"] == r.stopped["reason"]
    text = scan_text(r)
    assert "limit" in text.splitlines()[1] and "stopped at t = " in text and "joint limit" in text


def test_driven_joint_limit_keeps_the_events_before_it(tmp_path):
    # crank driven through the dead centre x_A = -pi/4 (type I, slider output) up to its limit x_A = 2,
    # before the other dead centre 3 pi / 4 > 2 is reached: events [type_I, limit], stop at the limit
    m = _model(tmp_path, {"A": (-2, 2)})
    a, b, N = -math.pi / 2, math.pi, 31
    r = scan(m, sweep={"A": (a, b, N)}, outputs=["slider"], show_progress=False)
    t_lim = (2.0 - a) / (b - a) * (N - 1)
    assert [ev.kinds for ev in r.events] == [("type_I",), ("limit",)]
    assert r.events[0].t == pytest.approx((-math.pi / 4 - a) / (b - a) * (N - 1), abs=1e-9)
    assert r.events[1].t == pytest.approx(t_lim, abs=1e-9) and r.events[1].drive[0] == pytest.approx(2.0, abs=1e-12)
    assert not r.completed and r.stopped["t"] == pytest.approx(t_lim, abs=1e-9)


def test_start_beyond_a_limit_stops_at_once(tmp_path, capsys):
    m = _model(tmp_path, {"P": (0.1, 0.5)})        # x_P = 0 at q0: below the lower limit
    r = scan(m, sweep={"A": (0.0, -0.6, 7)}, show_progress=False)
    (e,) = r.events
    assert e.t == 0.0 and e.kinds == ("limit",) and r.stopped["t"] == 0.0
    assert "beyond its lower limit" in r.stopped["reason"]
    assert main(["scan", str(tmp_path / "slider_crank_limits.toml"), "--sweep", "A=0:-0.6:7", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["completed"] is False and doc["events"][0]["kinds"] == ["limit"]


def test_limit_event_in_plot_and_page(tmp_path):
    pytest.importorskip("matplotlib")
    m = _model(tmp_path, {"P": (-1, 0.5)})
    fig, page = tmp_path / "s.png", tmp_path / "s.html"
    assert main(["scan", str(tmp_path / "slider_crank_limits.toml"), "--sweep", "A=0:-0.6:7",
                 "--plot", str(fig), "--html", str(page)]) == 0
    assert fig.stat().st_size > 1000
    assert "limit" in page.read_text()
    assert m.limits[3] == (-1.0, 0.5)


# ---------------------------------------------------------------------------- singular start

def _outer_dead_centre() -> np.ndarray:
    """Closed configuration at the outer dead centre x_A = -pi/4: B = (sqrt2, 0), C = (sqrt2 + sqrt5, 0).

    The rod turns from direction (2, -1) to (1, 0), by atan(1/2); joints are relative rotations.
    """
    rod = math.atan2(1.0, 2.0)
    x_a = -math.pi / 4
    return np.array([x_a, rod - x_a, -rod, SQ2 + SQ5 - 3])


@pytest.fixture(scope="module")
def slider_crank():
    return pinlocal.load(pinlocal.model_path("slider_crank"))


def test_start_at_a_dead_centre_is_an_event(slider_crank):
    # driven by the crank from the dead centre (type I with the slider as output) to pi: events at
    # t = 0 and at the other dead centre 3 pi / 4 (t = 16 on 21 samples over 5 pi / 4)
    q = _outer_dead_centre()
    assert slider_crank.closure_residual(q) < 1e-14
    r = scan(slider_crank, sweep={"A": (-math.pi / 4, math.pi, 21)}, q=q, outputs=["slider"], show_progress=False)
    assert r.completed
    assert [e.kinds for e in r.events] == [("type_I",), ("type_I",)]
    assert [e.t for e in r.events] == pytest.approx([0.0, 16.0], abs=1e-9)
    assert np.allclose(r.events[0].configuration, q, atol=1e-12)
    assert r.events[0].analysis["actuation"]["type_I"] is True
    # J itself is regular at a dead centre (rank 3): no constraint singularity in the trace
    assert r.trace.sigma_min[0] > 0.1


def test_start_at_a_turning_point_is_reported_and_stops(slider_crank):
    # driven by the slider from its largest value: a fold of the drive (and type II, slider = input)
    q = _outer_dead_centre()
    r = scan(slider_crank, sweep={"P": (q[3], 0.0, 11)}, q=q, show_progress=False)
    (e,) = r.events
    assert e.t == 0.0 and set(e.kinds) == {"turning", "type_II"}
    assert not r.completed and r.stopped["t"] == 0.0 and "turning point at the start" in r.stopped["reason"]


def test_start_at_a_bifurcation(tmp_path):
    # change-point 4-bar at x_A = pi/2 (all joints collinear: B = (-1, 0), C = (2, 0)): the crank does not
    # decide the branch; --branch picks one and the scan goes on
    m = pinlocal.load(pinlocal.model_path("change_point_four_bar"))
    h = math.pi / 2
    q = np.array([h, -h, h, h])       # crank +90 (B = (-1, 0)), coupler back along +x, rocker +90 (C = (2, 0))
    assert m.closure_residual(q) < 1e-14
    r = scan(m, sweep={"A": (h, h + 1.0, 11)}, q=q, show_progress=False)
    (e,) = r.events
    assert e.t == 0.0 and e.analysis["type"] == "bifurcation" and len(e.branches) == 2
    assert not r.completed and "--branch" in r.stopped["reason"]
    r2 = scan(m, sweep={"A": (h, h + 1.0, 11)}, q=q, branch=(1,), show_progress=False)
    assert r2.completed and r2.events[0].chosen == r.events[0].branches[0]
