"""Curve tracing on V and V^nu (pinlocal.motions) against independent references.

References: finite differences of the constraint map; the engine's numeric
evaluation (NumericRing) for the truncated system; Mechanism.closure_residual
(its own product of exponentials) for every traced point; the seed's kinematic
tangent cone of the folded 4-bar, C^K V = V(x1+x3, x2, x4) u V(x1+x2, x3+x2, x4-x2)
(SPEC 6); the seed's ker J of the double-Watt (its eq. for V^1) and the fact that
q0 is a cusp (two half-branches, one tangent ray, secant angle ~ rho^(1/2)).
"""
import io

import numpy as np
import pytest

import pinlocal
from pinlocal.expansion import evaluate
from pinlocal.motions import (LoopClosure, TruncatedSystem, candidate_motions, half_branch_starts,
                              kernel_basis, trace, trace_branch)
from pinlocal.progress import progress


def _model(name):
    return pinlocal.load(pinlocal.model_path(name))


def _fd_jacobian(system, x, h=1e-6):
    return np.array([(system.residual(x + h * e) - system.residual(x - h * e)) / (2 * h)
                     for e in np.eye(system.n)]).T


@pytest.mark.parametrize("name", ["double_watt", "bennett", "random_spatial_mixed", "slider_crank"])
def test_loop_closure_jacobian_matches_finite_differences(name):
    m = _model(name)
    s = LoopClosure.at(m)
    x = np.random.default_rng(3).standard_normal(m.n) * 0.3
    np.testing.assert_allclose(s.jacobian(x), _fd_jacobian(s, x), atol=1e-7)
    # the residual is f_l - I of the mechanism's own product of exponentials
    q = s.q0 + x
    assert np.max(np.abs(s.residual(x))) == pytest.approx(m.closure_residual(q), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("name,order", [("double_watt", 2), ("four_bar", 3), ("bennett", 3)])
def test_truncated_system_matches_engine_evaluation(name, order):
    m = _model(name)
    ts = TruncatedSystem.from_mechanism(m, order)
    X = np.random.default_rng(5).standard_normal((3, m.n)) * 0.2
    T = evaluate(m.substituted() if m.parameters else m, X, order)   # (B, gamma, order, 4, 4)
    for b in range(3):
        ref = T[b].sum(axis=1)[:, :3, :].reshape(-1)
        np.testing.assert_allclose(ts.residual(X[b]), ref, atol=1e-12)
        np.testing.assert_allclose(ts.jacobian(X[b]), _fd_jacobian(ts, X[b]), atol=1e-7)


def _seed_four_bar_rays():
    r1 = np.array([1.0, 0, -1, 0]) / np.sqrt(2)        # V(x1+x3, x2, x4)
    r2 = np.array([-1.0, 1, -1, 1]) / 2                 # V(x1+x2, x3+x2, x4-x2)
    return [r1, -r1, r2, -r2]


@pytest.mark.parametrize("system_kind", ["true", "truncated"])
def test_four_bar_half_branches_are_the_seed_tangent_cone(system_kind):
    m = _model("four_bar")
    s = LoopClosure.at(m) if system_kind == "true" else TruncatedSystem.from_mechanism(m, 2)
    P = half_branch_starts(s, 0.02)
    assert len(P) == 4
    U = P / np.linalg.norm(P, axis=1, keepdims=True)
    for ray in _seed_four_bar_rays():
        assert np.max(U @ ray) > 1 - 1e-6


def test_four_bar_branches_traced_on_true_cspace_stay_on_the_seed_lines():
    m = _model("four_bar")
    r1, _, r2, _ = _seed_four_bar_rays()
    Q1 = trace_branch(m, None, r1, steps=20, step_size=0.03)
    Q2 = trace_branch(m, None, -r2, steps=20, step_size=0.03)
    assert Q1.shape == (21, 4) and Q2.shape == (21, 4)
    assert np.all(Q1[0] == 0) and np.all(Q2[0] == 0)
    for Q in (Q1, Q2):
        assert max(m.closure_residual(q) for q in Q) < 1e-9
        assert np.linalg.norm(Q[-1]) > 0.5          # it really moved
    # the folded 4-bar's branches are these linear spaces exactly (seed: V^i = C^K V, i >= 2)
    np.testing.assert_allclose(Q1[:, 1], 0, atol=1e-9)
    np.testing.assert_allclose(Q1[:, 3], 0, atol=1e-9)
    np.testing.assert_allclose(Q1[:, 0] + Q1[:, 2], 0, atol=1e-9)
    np.testing.assert_allclose(Q2[:, 0] + Q2[:, 1], 0, atol=1e-9)
    np.testing.assert_allclose(Q2[:, 2] + Q2[:, 1], 0, atol=1e-9)
    np.testing.assert_allclose(Q2[:, 3] - Q2[:, 1], 0, atol=1e-9)


def test_generic_four_bar_traced_from_kernel_direction():
    m = _model("generic_four_bar")
    N = kernel_basis(m.jacobian())
    assert N.shape[1] == 1
    Q = trace_branch(m, None, N[:, 0], steps=25, step_size=0.02)
    assert Q.shape == (26, 4)
    assert max(m.closure_residual(q) for q in Q) < 1e-9
    steps = np.linalg.norm(np.diff(Q, axis=0), axis=1)
    assert np.all(steps > 0.01) and np.all(steps < 0.03)
    # the first step leaves along the kernel direction (to first order)
    d = (Q[1] - Q[0]) / np.linalg.norm(Q[1] - Q[0])
    assert d @ N[:, 0] > 0.999


def test_double_watt_cusp_two_half_branches_one_tangent():
    m = _model("double_watt")
    s = LoopClosure.at(m)
    angles = []
    for rho in (0.04, 0.01):
        P = half_branch_starts(s, rho)
        assert len(P) == 2
        U = P / np.linalg.norm(P, axis=1, keepdims=True)
        angles.append(np.arccos(np.clip(U[0] @ U[1], -1, 1)))
    # same side (a cusp, not a smooth curve through q0) and the secants close in like rho^(1/2)
    assert 0 < angles[1] < angles[0] < 0.5
    assert angles[0] / angles[1] == pytest.approx(2.0, rel=0.15)

    ms = candidate_motions(m, use_analysis=False)
    assert ms.rank == 8 and len(ms.motions) == 2
    t1, t2 = (mo.tangent for mo in ms.motions)
    assert t1 @ t2 > 0.999
    assert not any(mo.smooth for mo in ms.motions)
    # the tangent ray lies in the seed's V^1 = ker J (x1+x2, x1+x3, x1-x4, x5+x6, x5-x7, x5+x8, ...)
    x = (t1 + t2) / 2
    x1, x2, x3, x4, x5, x6, x7, x8, x9, x10 = x
    seed_v1 = [x1 + x2, x1 + x3, x1 - x4, x5 + x6, x5 - x7, x5 + x8, x1 - x5 - 3 * x9, x1 + 3 * x10 - x5]
    assert np.max(np.abs(seed_v1)) < 1e-3
    for mo in ms.motions:
        assert np.all(mo.q[0] == 0)
        assert mo.complete and len(mo.q) == 31
        assert np.max(mo.residuals) < 1e-9
        assert max(m.closure_residual(q) for q in mo.q) < 1e-9
    # the two half-branches are different motions
    assert np.linalg.norm(ms.motions[0].q[-1] - ms.motions[1].q[-1]) > 0.05


def test_regular_point_gives_both_signs_of_kernel_directions():
    m = _model("five_bar")
    ms = candidate_motions(m, use_analysis=False)
    d = ms.kernel.shape[1]
    assert d == 2
    assert len(ms.motions) == 2 * d
    for mo in ms.motions:
        assert np.max(mo.residuals) < 1e-9 and np.all(mo.q[0] == m.configuration())


def test_trace_reports_failure_instead_of_leaving_v():
    m = _model("generic_four_bar")
    s = LoopClosure.at(m)
    N = kernel_basis(m.jacobian())
    bad = np.ones(4) - N[:, 0] * (N[:, 0] @ np.ones(4))   # orthogonal to the only motion
    tr = trace(s, bad, steps=5, step_size=0.02)
    assert not tr.complete
    assert np.all(tr.residuals <= 1e-9)


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_progress_only_on_a_terminal():
    quiet = io.StringIO()
    assert list(progress(range(5), desc="x", stream=quiet)) == list(range(5))
    assert quiet.getvalue() == ""
    tty = _Tty()
    assert list(progress(iter(range(3)), total=3, desc="minors", stream=tty)) == [0, 1, 2]
    out = tty.getvalue()
    assert "minors" in out and "3/3" in out and out.endswith("\n")
