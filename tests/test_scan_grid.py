"""scan: 5-bar paths and grids against closed-form singular curves, design sweeps, Dask = serial."""
from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

import pinlocal
from pinlocal.scan.api import scan
from pinlocal.scan.report import scan_json
from pinlocal.screws import exp_screw

A1, A2 = np.array([-1.0, 0.0]), np.array([1.0, 0.0])


@pytest.fixture(scope="module")
def five_bar():
    return pinlocal.load(pinlocal.model_path("five_bar_symmetric"))


def _points(m, q):
    """B1, P, B2 of the symmetric 5-bar at q (forward kinematics of the screws)."""
    Y = m.screw_array()
    g1 = exp_screw(Y[0], q[0])
    g2 = g1 @ exp_screw(Y[1], q[1])
    g5 = exp_screw(Y[4], q[4])
    B1 = (g1 @ [-1, 1.5, 0, 1])[:2]
    P = (g2 @ [0, 1.5 + math.sqrt(3), 0, 1])[:2]
    B2 = (g5 @ [1, 1.5, 0, 1])[:2]
    return B1, P, B2


def test_five_bar_symmetric_drive_type_I_then_type_II_turning(five_bar):
    # x1 = -s, x5 = +s: B1 = (-1 + 1.5 sin s, 1.5 cos s), B2 mirrored, |B1 B2| = 2 - 3 sin s.
    # Type I (leg 1 extended, link3 output) where |P - A1| = 3.5: P_y = sqrt(3.5^2 - 1) with
    # P_y = 1.5 cos s + sqrt(4 - (1 - 1.5 sin s)^2); type II = turning for the inputs where the distal
    # links are collinear with P between B1 and B2 ... reached at s < 0: |B1 B2| = 2 - 3 sin s = 4.
    from scipy.optimize import brentq
    s = np.linspace(0.0, -1.0, 21)
    r = scan(five_bar, path={"1": -s, "5": s}, outputs=["link3"], show_progress=False)
    s_II = math.asin(-2.0 / 3.0)
    py = lambda u: 1.5 * math.cos(u) + math.sqrt(4 - (1 - 1.5 * math.sin(u)) ** 2) - math.sqrt(3.5 ** 2 - 1)
    kinds = [e.kinds for e in r.events]
    assert kinds[-1] == ("type_II", "turning") and not r.completed
    t_II = s_II / (s[1] - s[0])
    assert r.stopped["t"] == pytest.approx(t_II, abs=1e-9)
    B1, P, B2 = _points(five_bar, r.events[-1].configuration)
    assert np.linalg.norm(B1 - B2) == pytest.approx(4.0, abs=1e-9)
    assert r.events[-1].analysis["actuation"]["type_II"] is True
    typeI = [e for e in r.events if "type_I" in e.kinds]
    if py(0.0) * py(s_II) < 0:
        s_I = brentq(py, s_II, 0.0, xtol=1e-14)
        assert len(typeI) == 1 and typeI[0].t == pytest.approx(s_I / (s[1] - s[0]), abs=1e-9)
    else:
        assert not typeI


def test_five_bar_driven_through_type_II_by_the_end_effector_joint(five_bar):
    # inputs 1, 5; drive joint 1 at 0.3 and joint 3 (the angle between the distal links, 120 degrees
    # at q0).  The distal links are collinear (type II: with the inputs locked the linkage moves) at
    # x3 = 2 pi / 3; there |B1 B2| = 4 lies strictly between the folds d - 1.5 and d + 1.5 of this drive
    # (d = |B1 A2|), so the path goes through it: an event of the passive part, not a turning point
    N, top = 26, 2.5
    r = scan(five_bar, path={"1": np.full(N, 0.3), "3": np.linspace(0.0, top, N)}, inputs=["1", "5"],
             outputs=["link3"], show_progress=False)
    assert r.completed
    (ev,) = r.events
    assert ev.kinds == ("type_II",) and ev.monitor == "passive"
    assert ev.t == pytest.approx((2 * math.pi / 3) / (top / (N - 1)), abs=1e-9)
    B1, P, B2 = _points(five_bar, ev.configuration)
    assert np.linalg.norm(B1 - B2) == pytest.approx(4.0, abs=1e-9)
    assert ev.analysis["actuation"]["type_II"] is True and ev.analysis["type"] == "regular"


def test_five_bar_type_I_where_leg_1_folds(five_bar):
    # x1 = -0.3 fixed, joint 2 driven: link1 and link2 are aligned (leg 1 extended, A1, B1, P collinear)
    # at x2 = pi/6 (link2 at 60 degrees, link1 at 90 degrees in q0): type I with link3 as output
    r = scan(five_bar, path={"1": np.full(31, -0.3), "2": np.linspace(0.0, 1.5, 31)}, outputs=["link3"],
             show_progress=False)
    first = r.events[0]
    assert first.kinds == ("type_I",)
    assert first.t == pytest.approx((math.pi / 6) / 0.05, abs=1e-9)
    B1, P, B2 = _points(five_bar, first.configuration)
    assert np.linalg.norm(P - A1) == pytest.approx(3.5, abs=1e-9)


def test_five_bar_grid_singular_curves_match_closed_form(five_bar):
    r = scan(five_bar, sweep={"1": (-1, 1, 9), "5": (-1, 1, 9)}, outputs=["link3"], show_progress=False)
    g = r.grid
    assert g.sigma_min.shape == (9, 9) and np.isfinite(g.sigma_min).sum() >= 70
    assert any("type_I" in e.kinds for e in g.curves) and any("type_II" in e.kinds for e in g.curves)
    for e in g.curves:
        B1, P, B2 = _points(five_bar, e.configuration)
        assert np.allclose(e.configuration[[0, 4]], e.drive, atol=1e-12)
        if "type_II" in e.kinds:
            assert np.linalg.norm(B1 - B2) == pytest.approx(4.0, abs=1e-9)
        if "type_I" in e.kinds:
            rho = np.linalg.norm(P - A1)
            assert min(abs(rho - 3.5), abs(rho - 0.5)) < 1e-9
    doc = scan_json(r)
    assert set(doc) == {"model", "drive", "samples", "completed", "stopped", "events", "trace", "grid"}
    assert doc["samples"] == 81 and len(doc["grid"]["sigma_min"]) == 9


def test_design_sweep_locates_critical_designs():
    # flat 4-bar with joints at 0, 1, p, 3: isolated for 1 < p < 3, bifurcation otherwise
    m = pinlocal.load(pinlocal.model_path("flat_four_bar_family"))
    r = scan(m, sweep={"p": (0.55, 4.05, 8)}, show_progress=False)
    ch = r.designs.changes
    assert [c["value"] for c in ch] == pytest.approx([1.0, 3.0], abs=1e-8)
    assert [(c["below"], c["above"]) for c in ch] == [("bifurcation", "isolated"), ("isolated", "bifurcation")]
    values = np.linspace(0.55, 4.05, 8)
    assert list(r.designs.types) == ["isolated" if 1 < p < 3 else "bifurcation" for p in values]


def test_dask_cluster_gives_the_serial_result(five_bar):
    distributed = pytest.importorskip("distributed")
    kw = dict(sweep={"1": (-1, 1, 5), "5": (-1, 1, 5)}, outputs=["link3"], show_progress=False)
    serial = scan(five_bar, **kw)
    # everything sent to workers pickles: the mechanism, and the results that come back
    assert pickle.loads(pickle.dumps(five_bar)).joint_names == five_bar.joint_names
    assert json.dumps(scan_json(pickle.loads(pickle.dumps(serial)))) == json.dumps(scan_json(serial))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        parallel = scan(five_bar, scheduler=cluster.scheduler_address, **kw)
    assert json.dumps(scan_json(parallel)) == json.dumps(scan_json(serial))


@pytest.mark.parametrize("N", [16, 14])
def test_delta_robot_path_through_type_II_overlap(N):
    """Corpus delta (planar 5-bar, effector kept parallel): the connecting rods can only align folded,
    A1 = A2 (elbows coincide), where the effector swings about them with the motors locked (type II,
    constructed in closed form as in tests/test_actuation_corpus.py).  A straight motor path through
    the motor values of that configuration meets it at s = 1: on the sample t = 10 (N = 16), or between
    samples at t = 26/3 (N = 14), where the smallest singular value of the passive part is V-shaped
    and the test function does not change sign (a touching zero between accepted points)."""
    tac = pytest.importorskip("test_actuation_corpus")
    if not tac.CORPUS:
        pytest.skip("corpus not available (../shared)")
    P = tac.Planar(tac._robot("robot_delta"))
    m = P.m
    O1, A1_, E, A2_, O2 = (P.point(f) for f in ("mot1_rod1", "free1_rod1", "free2_rod1", "free1_rod2", "mot1_rod2"))
    r1, r2, l2 = (float(np.linalg.norm(v)) for v in (A1_ - O1, A2_ - O2, E - A2_))
    An = tac._circles(O1, r1, O2, r2, 1 if tac._cross(O2 - O1, A2_ - O1) > 0 else -1)
    En = An + l2 * (E - A2_) / np.linalg.norm(E - A2_)
    d2 = tac._angle(An - O2) - tac._angle(A2_ - O2)
    dc2 = tac._angle(En - An) - tac._angle(E - A2_)
    q2 = P.configuration({"rod1": tac._angle(An - O1) - tac._angle(A1_ - O1), "rod2": d2, "transmission_rod": d2,
                          "connecting_rod1": tac._angle(En - An) - tac._angle(E - A1_), "connecting_rod2": dc2,
                          "transmission_connecting_rod": dc2})
    assert m.closure_residual(q2) < 1e-12
    mot = [m.joint_index(j) for j in m.actuated]
    s = np.linspace(0.0, 1.5, N)             # s = 1 at t = (N - 1) / 1.5
    path = {j: P.q0[k] + s * (q2[k] - P.q0[k]) for j, k in zip(m.actuated, mot)}
    r = scan(m, path=path, outputs=["effector"], show_progress=False)
    assert r.completed
    (ev,) = [e for e in r.events if "type_II" in e.kinds]
    assert ev.t == pytest.approx((N - 1) / 1.5, abs=1e-9) and "turning" not in ev.kinds
    assert np.linalg.norm(P.point("free1_rod1", ev.configuration) - P.point("free1_rod2", ev.configuration)) < 1e-9
    assert ev.analysis["actuation"]["type_II"] is True
