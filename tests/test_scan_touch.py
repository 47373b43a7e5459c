"""scan: a singular value that touches zero between samples without changing sign (a double zero).

The symmetric 5-bar of ``models/five_bar_symmetric.toml`` (A1 = (-1, 0), A2 = (1, 0), proximal links 1.5,
distal 2, proximal angles theta_i = pi/2 + x_i), inputs x1, x5, link3 as output: leg 1 is stretched
(type I, |P - A1| = 3.5) at x1 = x5 = -pi/6, where both cranks are at 60 degrees and the linkage is
the q0 drawing translated: B1 = (-1/4, 3 sqrt3 / 4), P = B1 + (1, sqrt3) = A1 + 3.5 (1/2, sqrt3/2).
The type I curve of the input plane passes there; differentiating |P(phi) - B2(theta5)|^2 = 4 with
P = A1 + 3.5 u(phi) gives its tangent d theta5 / d phi = 7/3 (both dot products (P - B2) . u' equal
sqrt3), so the straight input path (x1, x5) = (-pi/6, -pi/6) + s (3, 7) touches the curve at s = 0
and leg 1 comes back without passing through the stretched position: the test function of [J; O]
has a double zero.  The samples are placed so that s = 0 falls at a chosen t* between samples.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import pinlocal
from pinlocal.scan.api import scan
from pinlocal.screws import exp_screw

A1 = np.array([-1.0, 0.0])


def _points(m, q):
    """B1, P of the symmetric 5-bar at q (forward kinematics of the screws)."""
    Y = m.screw_array()
    g1 = exp_screw(Y[0], q[0])
    g2 = g1 @ exp_screw(Y[1], q[1])
    return (g1 @ [-1, 1.5, 0, 1])[:2], (g2 @ [0, 1.5 + math.sqrt(3), 0, 1])[:2]


def _elbow(m, q) -> float:
    """cross(u(theta1), P - B1): zero where leg 1 is stretched, its sign the side of the elbow."""
    B1, P = _points(m, q)
    u = (B1 - A1) / 1.5
    return float(u[0] * (P - B1)[1] - u[1] * (P - B1)[0])


@pytest.fixture(scope="module")
def five_bar():
    return pinlocal.load(pinlocal.model_path("five_bar_symmetric"))


@pytest.mark.parametrize("t_star", [4.5, 4.37])
def test_touching_type_I_between_samples(five_bar, t_star):
    N, ds = 11, 0.03
    k = np.arange(N)
    path = {"1": -math.pi / 6 + 3 * ds * (k - t_star), "5": -math.pi / 6 + 7 * ds * (k - t_star)}
    r = scan(five_bar, path=path, outputs=["link3"], show_progress=False)
    assert r.completed
    # no sign change: the elbow of leg 1 stays on one side at every sample (a crossing would flip it)
    signs = {np.sign(_elbow(five_bar, q)) for q in r.configurations}
    assert len(signs) == 1
    (ev,) = r.events
    assert ev.kinds == ("type_I",) and ev.monitor == "output"
    assert ev.t == pytest.approx(t_star, abs=1e-9)
    assert np.allclose(ev.configuration[[0, 4]], [-math.pi / 6, -math.pi / 6], atol=1e-9)
    B1, P = _points(five_bar, ev.configuration)
    assert np.linalg.norm(P - A1) == pytest.approx(3.5, abs=1e-12)
    assert ev.analysis["actuation"]["type_I"] is True
