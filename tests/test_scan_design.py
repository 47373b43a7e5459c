"""scan: design sweeps along a path, the critical designs located to 1e-9 (closed-form references)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import pinlocal
from pinlocal.cli import main
from pinlocal.scan.api import scan
from pinlocal.scan.report import scan_text


def test_grashof_change_point_along_a_crank_path(capsys):
    # models/grashof_four_bar_family.toml: crank 1, coupler sqrt(4 + (c-1)^2), rocker sqrt(1 + c^2), ground 3;
    # Grashof's equality 1 + 3 = coupler + rocker squares to 15 c^2 - 12 c - 20 = 0
    m = pinlocal.load(pinlocal.model_path("grashof_four_bar_family"))
    c_star = (6 + 4 * math.sqrt(21)) / 15
    assert math.sqrt(4 + (c_star - 1) ** 2) + math.sqrt(1 + c_star ** 2) == pytest.approx(4.0, abs=1e-14)
    # from the command line (JSON), as the README shows it
    assert main(["scan", pinlocal.model_path("grashof_four_bar_family"), "--sweep", "c=1.3:1.9:4",
                 "--sweep", "A=0:2.5:11", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)["designs"]
    # below c* the crank cannot turn round (non-Grashof): the path stops at a turning point (type II,
    # the crank the input); above it turns (crank-rocker): nothing on the path
    assert d["types"] == ["type_II+turning" if c < c_star else "no event" for c in np.linspace(1.3, 1.9, 4)]
    (ch,) = d["changes"]
    assert ch["value"] == pytest.approx(c_star, abs=1e-9)
    assert (ch["below"], ch["above"]) == ("type_II+turning", "no event")
    lo, hi = ch["bracket"]
    assert lo < c_star < hi
    assert "fold" in ch["method"]


def test_event_leaving_the_path_end_by_bisection(tmp_path):
    # slider-crank with crank pin B = (1, h): the dead centre (type I, slider output) is at x_A = -atan(h),
    # inside the crank path 0 .. -0.6 exactly when h < tan(0.6): a change that is not a fold, bisected
    text = open(pinlocal.model_path("slider_crank")).read()
    text = text.replace("point = [1, 1, 0]", 'point = [1, "h", 0]').replace("[[joint]]", "[parameters]\nh = 1\n\n[[joint]]", 1)
    path = tmp_path / "slider_crank_h.toml"
    path.write_text(text)
    m = pinlocal.load(str(path))
    r = scan(m, sweep={"h": (0.5, 0.9, 3), "A": (0.0, -0.6, 4)}, outputs=["slider"], show_progress=False)
    (ch,) = r.designs.changes
    assert ch["value"] == pytest.approx(math.tan(0.6), abs=1e-9)
    assert (ch["below"], ch["above"]) == ("type_I", "no event") and "bisection" in ch["method"]
    lo, hi = ch["bracket"]
    assert hi - lo < 1e-9 and lo <= math.tan(0.6) + 1e-12 and hi >= math.tan(0.6) - 1e-12
    text = scan_text(r).splitlines()
    assert "  h = 0.5: type_I" in text and "  h = 0.9: no event" in text
    assert not any(line.startswith(("no singular configuration", "path completed")) for line in text)
