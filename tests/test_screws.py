"""se(3) algebra and instantaneous screws against independent references.

* bracket, ad, Ad, exp_screw against matrix identities and scipy.linalg.expm,
* S_i(q) = Ad_{g_i(q)} Y_i (Mechanism.loop_screws, jacobian) against central finite
  differences of f at random q: (d f / d q_j) f^-1 = hat(s_j S_j) (spatial velocity).
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

import pinlocal
from pinlocal.io.toml_model import mechanism_from_dict
from pinlocal.screws import (Ad, ad, bracket, bracket_c, cross_c, exp_screw, from_pinocchio, hat, hat_c,
                             helical_screw, inverse_transform, matmul_c, prismatic_screw, revolute_screw,
                             skew, to_pinocchio, vee)

SETTINGS = dict(deadline=None, derandomize=True)
seeds = st.integers(0, 2**31 - 1)


def _unit(rng):
    e = rng.normal(size=3)
    return e / np.linalg.norm(e)


def _screw(rng, kind):
    e, p = _unit(rng), rng.uniform(-2, 2, 3)
    if kind == "revolute":
        return np.concatenate([e, np.cross(p, e)])
    if kind == "prismatic":
        return np.concatenate([np.zeros(3), e])
    if kind == "helical":
        return np.concatenate([e, np.cross(p, e) + rng.uniform(-1, 1) * e])
    return rng.normal(size=6)                      # arbitrary twist (non-unit angular part)


KINDS = ["revolute", "prismatic", "helical", "general"]


@settings(max_examples=25, **SETTINGS)
@given(seeds)
def test_bracket_is_hat_commutator_and_ad(seed):
    rng = np.random.default_rng(seed)
    X, Y, W = rng.normal(size=(3, 6))
    B = bracket(X, Y)
    assert np.allclose(hat(B), hat(X) @ hat(Y) - hat(Y) @ hat(X), atol=1e-12)
    assert np.allclose(ad(X) @ Y, B, atol=1e-12)
    assert np.allclose(bracket_c(list(X), list(Y)), B, atol=1e-12)
    # Jacobi identity and antisymmetry
    jac = bracket(X, bracket(Y, W)) + bracket(Y, bracket(W, X)) + bracket(W, bracket(X, Y))
    assert np.allclose(jac, 0, atol=1e-10)
    assert np.allclose(bracket(X, Y), -bracket(Y, X), atol=1e-12)
    # ring-generic helpers equal the numpy versions
    assert np.allclose(np.array(hat_c(list(X))), hat(X)[:3], atol=0)
    A, C = rng.normal(size=(2, 3, 4))
    A4 = np.vstack([A, np.zeros(4)])
    C4 = np.vstack([C, np.zeros(4)])
    assert np.allclose(np.array(matmul_c(A.tolist(), C.tolist())), (A4 @ C4)[:3], atol=1e-12)
    assert np.allclose(cross_c(X[:3], Y[:3]), np.cross(X[:3], Y[:3]))
    assert np.allclose(skew(X[:3]) @ Y[:3], np.cross(X[:3], Y[:3]))
    assert np.allclose(vee(hat(X)), X)


@pytest.mark.parametrize("kind", KINDS)
@settings(max_examples=10, **SETTINGS)
@given(seed=seeds)
def test_exp_screw_matches_expm(kind, seed):
    rng = np.random.default_rng(seed)
    Y = _screw(rng, kind)
    q = rng.uniform(-3, 3)
    assert np.allclose(exp_screw(Y, q), scipy.linalg.expm(q * hat(Y)), atol=1e-10)
    # batched q
    qs = rng.uniform(-3, 3, size=4)
    G = exp_screw(Y, qs)
    for i, qi in enumerate(qs):
        assert np.allclose(G[i], scipy.linalg.expm(qi * hat(Y)), atol=1e-10)


@settings(max_examples=20, **SETTINGS)
@given(seeds)
def test_adjoint_identities(seed):
    rng = np.random.default_rng(seed)
    X, Y = rng.normal(size=(2, 6))
    q = rng.uniform(-2, 2)
    g = exp_screw(X, q)
    # hat(Ad_g Y) = g hat(Y) g^-1
    assert np.allclose(hat(Ad(g) @ Y), g @ hat(Y) @ np.linalg.inv(g), atol=1e-10)
    # Ad_{exp(q X)} = expm(q ad_X)
    assert np.allclose(Ad(g), scipy.linalg.expm(q * ad(X)), atol=1e-9)
    # Ad is a homomorphism, inverse_transform is the inverse
    h = exp_screw(Y, rng.uniform(-2, 2))
    assert np.allclose(Ad(g @ h), Ad(g) @ Ad(h), atol=1e-10)
    assert np.allclose(inverse_transform(g) @ g, np.eye(4), atol=1e-12)
    assert np.allclose(Ad(inverse_transform(g)), np.linalg.inv(Ad(g)), atol=1e-9)
    # Ad_g preserves the bracket
    assert np.allclose(Ad(g) @ bracket(X, Y), bracket(Ad(g) @ X, Ad(g) @ Y), atol=1e-9)


def test_joint_screw_constructors_by_hand():
    # revolute about z through (1, 0, 0): v = p x e = (0, -1, 0)
    assert revolute_screw([0, 0, 1], [1, 0, 0]) == [0, 0, 1, 0, -1, 0]
    assert prismatic_screw([0, 1, 0]) == [0, 0, 0, 0, 1, 0]
    assert helical_screw([0, 0, 1], [1, 0, 0], 2) == [0, 0, 1, 0, -1, 2]
    # a helical joint advances pitch * angle along its axis
    g = exp_screw(np.array(helical_screw([0, 0, 1], [0, 0, 0], 0.5)), np.pi)
    assert np.allclose(g[:3, 3], [0, 0, 0.5 * np.pi])
    Y = np.arange(6.0)
    assert np.array_equal(from_pinocchio(to_pinocchio(Y)), Y)
    assert np.array_equal(to_pinocchio(Y), [3, 4, 5, 0, 1, 2])


# ------------------------------------------------------- instantaneous screws

def _random_model(rng, n_joints, loops=1):
    joints = []
    for i in range(n_joints):
        kind = rng.choice(["revolute", "revolute", "prismatic", "helical"])
        e = _unit(rng).tolist()
        d = {"name": f"j{i}", "type": str(kind), "axis": e}
        if kind != "prismatic":
            d["point"] = rng.uniform(-1, 1, 3).tolist()
        if kind == "helical":
            d["pitch"] = float(rng.uniform(-0.5, 0.5))
        joints.append(d)
    idx = list(range(n_joints))
    lps = []
    for l in range(loops):
        sub = rng.permutation(idx)[: max(3, n_joints - l)] if l else rng.permutation(idx)
        lps.append({"name": f"L{l}", "joints": [("-" if rng.random() < 0.4 else "") + f"j{i}" for i in sub]})
    return mechanism_from_dict({"joint": joints, "loop": lps}, source="<random>")


@settings(max_examples=20, **SETTINGS)
@given(seeds, st.integers(3, 8), st.integers(1, 2))
def test_loop_screws_are_spatial_velocities_of_f(seed, n, loops):
    rng = np.random.default_rng(seed)
    m = _random_model(rng, n, loops)
    q = rng.uniform(-np.pi, np.pi, m.n)
    h = 1e-5
    J = m.jacobian(q)
    for l, loop in enumerate(m.loops):
        f = m.loop_transform(l, q)
        finv = np.linalg.inv(f)
        S = m.loop_screws(l, q)
        for k, j in enumerate(loop.joints):
            dq = np.zeros(m.n)
            dq[j] = h
            df = (m.loop_transform(l, q + dq) - m.loop_transform(l, q - dq)) / (2 * h)
            V = df @ finv
            assert np.allclose(V[3], 0, atol=1e-9)
            assert np.allclose(V, hat(S[k]), atol=1e-7), (l, k)
            assert np.allclose(J[6 * l:6 * l + 6, j], S[k], atol=1e-12)
        # joints outside the loop have zero columns
        outside = [j for j in range(m.n) if j not in loop.joints]
        assert np.allclose(J[6 * l:6 * l + 6, outside], 0)


def test_loop_screws_at_reference_are_signed_model_screws():
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    Y = m.screw_array()
    for l, loop in enumerate(m.loops):
        S = m.loop_screws(l)
        for k, (j, s) in enumerate(zip(loop.joints, loop.signs)):
            assert np.array_equal(S[k], s * Y[j])


@settings(max_examples=10, **SETTINGS)
@given(seeds, st.integers(3, 7), st.integers(1, 4))
def test_engine_at_random_configuration_matches_f_along_a_line(seed, n, order):
    """Expansion at q != 0 (screws Ad_{g(q)} Y, floating): f(q + t x) = I + sum_k t^k T_k(x) + O(t^(K+1)).

    The loop is made to close at q by the constant closure C = (prod exp(s_j q_j Y_j))^-1
    (Loop.closure); f is evaluated directly with exp_screw, so the check is independent of
    the recursion.
    """
    from dataclasses import replace

    from pinlocal.expansion import evaluate
    rng = np.random.default_rng(seed)
    m = _random_model(rng, n, 1)
    q = rng.uniform(-np.pi, np.pi, m.n)
    C = np.linalg.inv(m.loop_transform(0, q))
    m = replace(m, loops=(replace(m.loops[0], closure=tuple(map(tuple, C))),))
    assert m.closure_residual(q) < 1e-12
    x = rng.normal(size=m.n)
    T = evaluate(m, x, order, q=q)[0, 0]             # (order, 4, 4) Taylor terms at q
    errs = []
    for t in (0.02, 0.01):
        approx = np.eye(4) + sum(t**k * T[k - 1] for k in range(1, order + 1))
        errs.append(np.max(np.abs(m.loop_transform(0, q + t * x) - approx)))
    # halving t divides the remainder by about 2^(K+1)
    assert errs[1] < errs[0] / 2 ** (order + 1) * 1.6 or errs[1] < 1e-13
