"""The example-parallel-robots corpus (runs only when ../shared/corpus exists).

Reference: the first-order figures of the corpus README, measured there with Pinocchio (rank of
the closure Jacobian at a configuration assembled from q = 0).  A 3d closure is a spherical joint
here (SPEC 2): 3 more joints and 3 more rows of rank, the same differential DOF.
"""
from __future__ import annotations

import importlib.util
import os

import numpy as np
import pytest

import pinlocal
from pinlocal.assembly import assemble, gimbal_margins
from pinlocal.io.pinocchio import check

from conftest import ROOT, SHARED_CORPUS as CORPUS

pytestmark = pytest.mark.skipif(not os.path.isdir(CORPUS), reason="corpus folder not present")

# README table: joints, loops, rank, differential DOF, motors (Pinocchio's 3d constraint: 3 rows)
README = {
    "5bar_linkage": (6, 1, 3, 3, 2),
    "5bar_linkage_iso3d": (5, 1, 3, 2, 2),
    "cassie_like": (19, 2, 12, 7, 5),
    "robot_delta": (14, 3, 9, 5, 2),
    "digit_like": (27, 3, 18, 9, 6),
    "talos_like": (13, 1, 6, 7, 6),
}


@pytest.mark.parametrize("robot", sorted(README))
def test_corpus_robot_matches_readme(robot):
    m = pinlocal.load(os.path.join(CORPUS, robot, "robot.urdf"))
    n3 = 3 * sum(c.kind == "3d" for c in m.robot.closures)
    joints, loops, rank, ddof, motors = README[robot]
    assert (m.n - n3, m.gamma, len(m.actuated)) == (joints, loops, motors)
    assert m.closure_residual() > 1e-6                    # not closed at q = 0 ...
    a = assemble(m)                                       # ... assembled from q = 0
    assert a.closure_residual() < 1e-12
    s = np.linalg.svd(a.jacobian(), compute_uv=False)
    r = int(np.sum(s > 1e-9 * s[0]))
    assert (r - n3, a.n - r) == (rank, ddof)
    # no spherical triple is left near its gimbal singularity
    assert all(v >= 0.3 for v in gimbal_margins(a).values())
    assert check(a, samples=3).ok


def test_corpus_report_writes_a_table(tmp_path):
    spec = importlib.util.spec_from_file_location("corpus_report", os.path.join(ROOT, "examples", "corpus_report.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "corpus.md"
    assert mod.main([CORPUS, "--out", str(out)]) == 0
    text = out.read_text()
    assert text.count("| yes") == len(README)
    for robot in README:
        assert f"| {robot} |" in text
