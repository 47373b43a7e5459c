"""The actuation examples run and decide their cases as their docstrings say."""
from __future__ import annotations

import importlib.util
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _example(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(ROOT, "examples", f"{name}.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_five_bar_singularities_example(tmp_path, capsys):
    pytest.importorskip("meshcat")
    res = _example("five_bar_singularities").run(str(tmp_path))
    flags = {k: (a.type_I, a.type_II, a.locked.finite) for k, a in res.items()}
    assert flags == {"generic": (False, False, False), "type_I": (True, False, False),
                     "type_II": (False, True, False), "both": (True, True, False),
                     "self_motion": (False, True, True)}
    assert res["type_II"].locked.rigidity_order == 2 and res["type_I"].welded.rigidity_order == 2
    for k in res:
        assert (tmp_path / f"{k}.html").stat().st_size > 10000
    assert "shaky, not a self-motion" in capsys.readouterr().out


def test_delta_example(tmp_path):
    pytest.importorskip("meshcat")
    res = _example("delta_actuation").run(str(tmp_path), None)
    over, gen = res["overlap"].actuation, res["generic"].actuation
    assert over.type_II and over.locked.finite and over.generic.idle == 1 and over.idle_joints == [["tip2", "pin"]]
    assert not gen.type_II and gen.at.passive == 1
    assert (tmp_path / "delta_overlap.html").exists()
