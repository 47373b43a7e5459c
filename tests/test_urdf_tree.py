"""yourdfpy's reading of a URDF joint tree against Pinocchio's (``pinlocal check``)."""
from __future__ import annotations

import dataclasses
import json
import os

import numpy as np
import pytest

from pinlocal.cli import main
from pinlocal.io.urdf import _precheck
from pinlocal.io.urdf_tree import compare_trees, pinocchio_tree, yourdfpy_tree

from conftest import SHARED_CORPUS

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RSSR = os.path.join(ROOT, "models", "rssr.urdf")


def _robots():
    out = [RSSR]
    if os.path.isdir(SHARED_CORPUS):
        for name in sorted(os.listdir(SHARED_CORPUS)):
            folder = os.path.join(SHARED_CORPUS, name)
            out += [os.path.join(folder, f) for f in sorted(os.listdir(folder)) if f.endswith(".urdf")] \
                if os.path.isdir(folder) else []
    return out


@pytest.mark.parametrize("path", _robots(), ids=lambda p: os.path.basename(os.path.dirname(p)))
def test_two_parsers_agree_on_every_robot(path):
    ref, pin_tree = yourdfpy_tree(path), pinocchio_tree(path, _precheck(path))
    assert len(ref) == len(pin_tree) > 0
    assert compare_trees(ref, pin_tree) == []


def test_the_comparison_sees_every_kind_of_tampering():
    ref = yourdfpy_tree(RSSR)
    pin_tree = pinocchio_tree(RSSR, _precheck(RSSR))
    name = sorted(ref)[0]
    j = ref[name]
    cases = {
        "axis": dataclasses.replace(j, axis=-j.axis),
        "origin": dataclasses.replace(j, placement=j.placement + np.pad(np.array([[0, 0, 0, 1e-3]]), ((0, 3), (0, 0)))),
        "limits": dataclasses.replace(j, limits=(-1.0, 1.0) if j.limits is None else (j.limits[0], j.limits[1] + 0.1)),
        "mimic": dataclasses.replace(j, mimic=(sorted(ref)[1], 2.0, 0.0)),
        "type": dataclasses.replace(j, type="prismatic"),
    }
    for what, tampered in cases.items():
        diffs = compare_trees({**ref, name: tampered}, pin_tree)
        assert len(diffs) == 1 and name in diffs[0] and what in diffs[0], (what, diffs)
    missing = compare_trees({k: v for k, v in ref.items() if k != name}, pin_tree)
    assert len(missing) == 1 and "absent" in missing[0]


def test_check_reports_the_second_parse(capsys):
    assert main(["check", RSSR, "--samples", "2", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["urdf_tree"]["differences"] == [] and doc["urdf_tree"]["joints"] > 0
    assert main(["check", RSSR, "--samples", "2"]) == 0
    assert "yourdfpy" in capsys.readouterr().out
