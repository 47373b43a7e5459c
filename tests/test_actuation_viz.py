"""The actuation layer of `show`: inputs marked, output frames, type-II motion animated or drawn as arrows."""
from __future__ import annotations

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_actuation import FIVE_BARS, five_bar  # noqa: E402

from pinlocal.actuation import analyze, self_motions  # noqa: E402


class _Node:
    """A stand-in for a meshcat Visualizer that records which paths got objects."""

    def __init__(self, path: str, log: dict):
        self.path, self.log = path, log

    def __getitem__(self, key):
        return _Node(f"{self.path}/{key}".strip("/"), self.log)

    def set_object(self, *args, **kw):
        self.log.setdefault(self.path, []).append("object")

    def set_transform(self, T):
        self.log.setdefault(self.path, []).append(np.asarray(T, dtype=float))

    def delete(self):
        for k in [k for k in self.log if k.startswith(self.path)]:
            del self.log[k]

    def set_property(self, *args):
        pass


class _View:
    radius = 3.0
    up = np.array([0.0, 1.0, 0.0])
    right = np.array([1.0, 0.0, 0.0])


def _draw(case):
    pytest.importorskip("meshcat")
    from pinlocal.viz.actuation_scene import draw_actuation
    m = five_bar(*FIVE_BARS[case])
    act = analyze(m, outputs=["distal1"]).actuation
    log: dict = {}
    rows, overlay = draw_actuation(_Node("", log), m, None, act, _View())
    return act, log, rows, overlay


def test_infinitesimal_type_II_is_arrows_not_a_motion():
    act, log, rows, overlay = _draw("type_II")
    assert self_motions(act) == []                     # nothing animated
    sleeves = {p for p in log if p.startswith("pinlocal/actuation/inputs/")}
    assert sleeves == {"pinlocal/actuation/inputs/base1", "pinlocal/actuation/inputs/base2"}
    assert any(p.startswith("pinlocal/actuation/outputs/distal1") for p in log)
    shafts = [p for p in log if p.startswith("pinlocal/actuation/type_II/") and p.endswith("/shaft")]
    assert len(shafts) == 1                            # only the tip P moves (the cranks are locked)
    assert "shaky" in overlay and "arrows on 1 joint point" in overlay


def test_finite_type_II_is_animated():
    act, log, rows, overlay = _draw("finite_II")
    assert not any(p.startswith("pinlocal/actuation/type_II") for p in log)
    ms = self_motions(act, steps=8)
    assert len(ms) == 2 and all(mo.source == "locked" and mo.complete for mo in ms)
    for mo in ms:
        assert np.max(mo.residuals) < 1e-9
        assert np.allclose(mo.q[:, [0, 4]], 0.0)       # the inputs stay locked along the whole motion
        assert np.ptp(mo.q[:, 1]) > 0.1                # ... and the linkage really moves
    assert "self-motion" in overlay


def test_show_html_with_actuation(tmp_path):
    pytest.importorskip("meshcat")
    from test_actuation import _cli, _write_toml
    path = _write_toml(tmp_path, FIVE_BARS["finite_II"])
    out = tmp_path / "page.html"
    r = _cli("show", path, "--outputs", "distal1", "--html", str(out), "--steps", "6")
    assert r.returncode == 0, r.stderr
    html = out.read_text()
    assert "pinlocal-actuation" in html and "type II branch" in html
