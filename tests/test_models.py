"""Shipped models: they load, close, and have the (exact) rank their descriptions state.

The expected ranks are hand-derived: a planar revolute loop has rank 1 + (dimension of the affine
hull of its joint points), so 3 for non-collinear and 2 for collinear points; a prismatic joint
along the guide adds the direction (0; e); Bennett's linkage is a 3-system (rank 3, 1 DOF);
generic spatial loops of >= 6 joints have rank 6; the 6-UPS platform has 6 DOF, rank 36 - 6 = 30;
the seed gives rank 2 for the folded 4-bar and 8 for the double-Watt.  The rank is computed
exactly with flint's fmpq_mat from the joint screws and loop signs (not from Mechanism.jacobian).
"""
from __future__ import annotations

import glob
import importlib.util
import math
import os

import flint
import numpy as np
import pytest
import sympy as sp
from scipy.optimize import least_squares

import pinlocal

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# model: (joints n, loops gamma, exact rank of J at q0)
EXPECTED = {
    "four_bar": (4, 1, 2),
    "double_watt": (10, 3, 8),
    "generic_four_bar": (4, 1, 3),
    "parallelogram_flat": (4, 1, 2),
    "flat_triangle": (3, 1, 2),
    "five_bar": (5, 1, 3),
    "slider_crank": (4, 1, 3),
    "bennett": (4, 1, 3),
    "random_spatial_6r": (6, 1, 6),
    "random_spatial_7r": (7, 1, 6),
    "random_spatial_mixed": (7, 1, 6),
    "stewart_gough": (36, 5, 30),
}
MINE = [k for k in EXPECTED if k not in ("four_bar", "double_watt")]


def _exact_jacobian(m):
    rows = 6 * m.gamma
    J = [[sp.Integer(0)] * m.n for _ in range(rows)]
    for l, loop in enumerate(m.loops):
        for j, s in zip(loop.joints, loop.signs):
            for r in range(6):
                J[6 * l + r][j] += s * sp.Rational(m.joints[j].screw[r])
    return flint.fmpq_mat(rows, m.n, [flint.fmpq(int(x.p), int(x.q)) for row in J for x in row])


def test_every_shipped_toml_model_loads_and_closes():
    names = {os.path.splitext(os.path.basename(p))[0] for p in glob.glob(os.path.join(ROOT, "models", "*.toml"))}
    assert set(EXPECTED) <= names
    for name in sorted(names):
        m = pinlocal.load(pinlocal.model_path(name))
        assert m.description.strip(), name
        assert m.closure_residual(m.q0) < 1e-9, name


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_model_loads_closes_and_has_stated_rank(name):
    m = pinlocal.load(pinlocal.model_path(name))
    n, gamma, rank = EXPECTED[name]
    assert (m.n, m.gamma) == (n, gamma)
    assert m.description.strip()
    ms = m.substituted() if m.parameters else m
    assert ms.exact
    assert ms.closure_residual() == 0.0
    assert _exact_jacobian(ms).rank() == rank
    # the floating Jacobian agrees (relative tolerance on the singular values)
    sv = np.linalg.svd(ms.jacobian(), compute_uv=False)
    assert int(np.sum(sv > 1e-10 * sv[0])) == rank
    if name in MINE:
        assert f"rank {rank}" in m.description


def test_feature_coverage():
    """bodies (computed FCs), prismatic and helical joints each occur in some model."""
    ms = [pinlocal.load(pinlocal.model_path(k)) for k in MINE]
    assert any(all(j.bodies for j in m.joints) for m in ms)
    types = {j.type for m in ms for j in m.joints}
    assert {"revolute", "prismatic", "helical"} <= types
    sg = pinlocal.load(pinlocal.model_path("stewart_gough"))
    # the 5 computed FCs each run through two legs (6 + 6 joints) and all contain leg 1
    assert [len(lp.joints) for lp in sg.loops] == [12] * 5
    leg1 = set(range(6))
    assert all(leg1 <= set(lp.joints) for lp in sg.loops)


def test_generated_models_are_up_to_date():
    spec = importlib.util.spec_from_file_location("model_generators",
                                                  os.path.join(ROOT, "benchmarks", "model_generators.py"))
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    for fn, text in [("bennett.toml", gen.bennett_toml()), ("stewart_gough.toml", gen.stewart_gough_toml())]:
        with open(os.path.join(ROOT, "models", fn)) as fh:
            assert fh.read() == text, fn


# ------------------------------------------------------------- local behaviour checks

def _dh(theta, a, alpha):
    c, s, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s], [0, sa, ca, 0], [0, 0, 0, 1]])


def test_bennett_geometry_and_motion():
    """Float DH with trigonometry (independent of the rational construction): the loop closes at the
    model's angles and along Bennett's one-parameter motion, and the model's axes are the DH z axes."""
    alpha, beta = 2 * math.atan(1 / 3), 2 * math.atan(1 / 2)
    a, b = math.sin(alpha), math.sin(beta)
    k = math.sin((beta + alpha) / 2) / math.sin((beta - alpha) / 2)

    def chain(t1):
        t2 = 2 * math.atan(k / math.tan(t1 / 2))
        return [t1, t2, -t1, -t2]

    def frames(th):
        T, out = np.eye(4), []
        for t, ln, al in zip(th, [a, b, a, b], [alpha, beta, alpha, beta]):
            out.append(T)
            T = T @ _dh(t, ln, al)
        return out, T

    th0 = chain(2 * math.atan(0.5))
    F, T = frames(th0)
    assert np.allclose(T, np.eye(4), atol=1e-12)
    m = pinlocal.load(pinlocal.model_path("bennett"))
    Y = m.screw_array()
    for i in range(4):
        e, p = F[i][:3, 2], F[i][:3, 3]
        assert np.allclose(Y[i], np.concatenate([e, np.cross(p, e)]), atol=1e-12)
    # Bennett's motion: q(t) = theta(t) - theta0 closes the model's loop (a curve through q0)
    for dt in (0.05, -0.1, 0.3):
        q = np.array(chain(th0[0] + dt)) - np.array(th0)
        assert m.closure_residual(q) < 1e-12
        assert np.linalg.norm(q) > 1e-3


def _planar_residual(m, x):
    f = m.loop_transform(0, x)
    return np.array([f[1, 0], f[0, 3], f[1, 3]])


def test_parallelogram_two_branches_through_q0():
    """Two curves of closed configurations leave q0: the parallelogram mode x = t(1,-1,1,-1) exactly,
    and a second (anti-parallelogram) one found by least squares with x1 = t fixed."""
    m = pinlocal.load(pinlocal.model_path("parallelogram_flat")).substituted()
    t = 0.05
    assert m.closure_residual(t * np.array([1, -1, 1, -1])) < 1e-14
    rng = np.random.default_rng(0)
    sols = []
    for _ in range(60):
        r = least_squares(lambda y: _planar_residual(m, np.r_[t, y]), rng.uniform(-0.2, 0.2, 3),
                          xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.max(np.abs(r.fun)) < 1e-12 and np.max(np.abs(r.x)) < 0.3:
            assert m.closure_residual(np.r_[t, r.x]) < 1e-10
            sols.append(r.x / t)
    sols = np.array(sols)
    distinct = [s for i, s in enumerate(sols) if all(np.linalg.norm(s - o) > 1e-3 for o in sols[:i])]
    assert len(distinct) == 2
    assert any(np.allclose(s, [-1, 1, -1], atol=1e-6) for s in distinct)


def test_flat_triangle_has_no_closed_configuration_nearby():
    """Least squares from random starts in a ball of radius 0.3 never lands on a closed configuration
    away from q0: the residual at any |x| >= 0.05 stays far from zero (isolated point)."""
    m = pinlocal.load(pinlocal.model_path("flat_triangle"))
    rng = np.random.default_rng(1)
    for _ in range(30):
        r = least_squares(lambda x: _planar_residual(m, x), rng.uniform(-0.3, 0.3, 3))
        if np.linalg.norm(r.x) >= 0.05:
            assert np.max(np.abs(r.fun)) > 1e-5
    # second-order rigidity: all joints lie on the x axis, so every column of J has v_x = p_y = 0 and
    # the image of J is {v_x = 0}; along the only infinitesimal motion (kernel of J: x = (1, -2, 1))
    # the translation error in x is quadratic and non-zero, i.e. d^2 f(x) is not in the image of J
    for t in (0.1, 0.05, 0.01):
        f = m.loop_transform(0, t * np.array([1.0, -2.0, 1.0]))
        assert abs(f[0, 3]) > 0.5 * t * t
