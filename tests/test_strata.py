"""Rank strata L_k (seed eqs. Lk, Lknu, Kki), pinlocal.strata.

Independent references:
* the seed's "Analysis of L_i" (SPEC 6): 4-bar L_3^i = {0} and C^K L_3 = {0}; double-Watt
  L_9^2 = {0}, a kinematic singularity;
* the seed's literal formulation (eq. Lknu with all structurally non-zero minors,
  :func:`lk_system`) against the Schur formulation used by analyze;
* numpy: the Schur complement of J(x) from Mechanism.jacobian at small x, and the numerical
  rank of J at points of V near q0 (Newton-projected onto the loop constraints);
* hand-derived geometry: Bennett's linkage moves with rank 3 (a 3-system of screws), the flat
  triangle is rigid, a generic 4-bar has full rank.
"""
from dataclasses import replace
from math import factorial

import flint
import numpy as np
import pytest
import sympy as sp

import pinlocal
from pinlocal.local import germ, reduce
from pinlocal.minors import minor_differentials
from pinlocal.strata import lk_system, rank_strata, schur_complement, schur_in_u, stratum_equations


def _load(name):
    return pinlocal.load(pinlocal.model_path(name))


def _project_to_V(mech, q, iters=30):
    """Gauss-Newton on the loop residuals vee(log f_l) (numpy), from q."""
    from scipy.linalg import logm
    for _ in range(iters):
        res = []
        for l in range(mech.gamma):
            F = np.real(logm(mech.loop_transform(l, q)))
            res.extend([F[2, 1], F[0, 2], F[1, 0], F[0, 3], F[1, 3], F[2, 3]])
        res = np.array(res)
        if np.max(np.abs(res)) < 1e-13:
            break
        q = q - np.linalg.lstsq(mech.jacobian(q), res, rcond=None)[0]
    return q


def _numeric_rank(J, tol=1e-8):
    s = np.linalg.svd(J, compute_uv=False)
    return int(np.sum(s > tol * s[0]))


def test_four_bar_l3_is_the_point_q0():
    m = _load("four_bar")
    red = reduce(m, 4)
    s = rank_strata(m, red)
    assert (s.rank, s.max_rank) == (2, 3)
    assert s.strata == [(3, 0)]
    assert s.kinematic is True
    assert s.cones[3].dimension == 0               # seed: C^K L_3 = {0}
    assert s.equations["seed"][3] == 80 and s.equations["schur"][3] == 2
    # the seed's literal L_3^i (eq. Lknu) for i = 2, 3: {0}
    for nu in (2, 3):
        assert lk_system(m, 3, nu).local_dimension == 0


def test_double_watt_l9_second_order_is_the_point_q0():
    m = _load("double_watt")
    red = reduce(m, 4)
    s = rank_strata(m, red)
    assert (s.rank, s.max_rank) == (8, 9)
    assert s.strata == [(9, 0)] and s.kinematic is True
    assert s.cones[9].dimension == 0               # seed: C^K L_9 = {0}
    assert s.equations["seed"][9] == 486200 and s.equations["schur"][9] == 2
    lk = lk_system(m, 9, 2)                        # seed: L_9^2 = {0}
    assert lk.local_dimension == 0 and lk.formed == 10


def test_double_watt_rank_nine_at_points_of_v_near_q0():
    # independent numeric check of "rank 9 near q0 on V except at q0"
    m = _load("double_watt")
    red = reduce(m, 6)
    gV = germ(red.g, red.d, red.order, red.exact)
    assert gV.local_dimension == 1 and gV.half_branches
    for h in gV.half_branches:
        for s_ in (1e-2, 3e-2):
            q = _project_to_V(m, red.x_at(h.point(s_)))
            assert m.closure_residual(q) < 1e-10
            assert 0 < np.linalg.norm(q) < 0.5
            assert _numeric_rank(m.jacobian(q)) == 9
    assert _numeric_rank(m.jacobian()) == 8


def test_bennett_rank_three_along_v_constraint_not_kinematic():
    m = _load("bennett")
    red = reduce(m, 5)
    s = rank_strata(m, red)
    assert (s.rank, s.max_rank) == (3, 4)          # the open 4R chain has rank 4
    assert s.strata == [(4, 1)]                    # L_4 = V near q0 (a curve)
    assert s.kinematic is False
    # numeric: points of the Bennett motion near q0 have rank 3
    gV = germ(red.g, red.d, red.order, red.exact)
    for h in gV.half_branches:
        q = _project_to_V(m, red.x_at(h.point(0.05)))
        assert m.closure_residual(q) < 1e-10 and np.linalg.norm(q) > 1e-3
        assert _numeric_rank(m.jacobian(q)) == 3


def test_flat_triangle_and_generic_four_bar():
    tri = _load("flat_triangle")
    s = rank_strata(tri, reduce(tri, 4))
    assert s.strata == [(3, 0)] and s.kinematic is False     # V = {q0}: rank constant on V
    g4 = _load("generic_four_bar")
    s = rank_strata(g4, reduce(g4, 4))
    assert s.strata == [] and s.kinematic is False and s.max_rank == s.rank == 3


@pytest.mark.parametrize("name,order", [("four_bar", 3), ("double_watt", 3), ("bennett", 3)])
def test_schur_series_matches_numpy_schur_complement(name, order):
    m = _load(name)
    m = m.substituted() if m.parameters else m
    sc = schur_complement(m, order)
    rng = np.random.default_rng(3)
    d0 = rng.normal(size=m.n)
    errs = []
    for h in (4e-3, 2e-3):
        x = h * d0
        J = m.jacobian(x)
        A = J[np.ix_(sc.pivot_rows, sc.pivot_cols)]
        B = J[np.ix_(sc.pivot_rows, sc.S_cols)]
        C = J[np.ix_(sc.S_rows, sc.pivot_cols)]
        D = J[np.ix_(sc.S_rows, sc.S_cols)]
        S_true = D - C @ np.linalg.solve(A, B)
        S_ser = np.array([[sc.series.ops.evaluate(e, x) for e in row] for row in sc.S])
        errs.append(np.max(np.abs(S_true - S_ser)))
        assert errs[-1] < 1e-3 * max(1e-3, np.max(np.abs(S_true)))
    # the truncation error shrinks like h^(order+1)
    assert errs[1] < errs[0] * 0.5 ** (order + 0.5)


@pytest.mark.parametrize("name,k", [("four_bar", 3), ("parallelogram_flat", 3), ("double_watt", 9),
                                    ("bennett", 4), ("flat_triangle", 3)])
def test_schur_and_full_minors_give_the_same_germ(name, k):
    m = _load(name)
    m = m.substituted() if m.parameters else m
    K = 4
    red = reduce(m, K)
    # full formulation: every structurally non-zero k-minor m(x) = sum d^nu m / nu!, composed with x(u)
    res = minor_differentials(m, k, K)
    ops = res.series.ops
    full = []
    for mm in res.minors:
        acc = ops.zero()
        for nu in range(1, K + 1):
            acc = acc + ops.scale(mm.differentials[nu], flint.fmpq(1, factorial(nu)))
        c = red.compose(acc)
        if not c.is_zero():
            full.append(c)
    S_u, _, _, r = schur_in_u(red, red.tol)
    schur = stratum_equations(red, S_u, r, k)
    g_full = germ(list(red.g) + full, red.d, K, red.exact)
    g_schur = germ(list(red.g) + schur, red.d, K, red.exact)
    assert g_full.local_dimension == g_schur.local_dimension
    assert len(g_full.half_branches) == len(g_schur.half_branches)
    assert (g_full.min_order is None) == (g_schur.min_order is None)
    from pinlocal.strata import _linear_rank, stratum_cone
    c_full = stratum_cone(red, g_full, _linear_rank(list(red.g) + full, red.d, True, 1e-9))
    c_schur = stratum_cone(red, g_schur, _linear_rank(list(red.g) + schur, red.d, True, 1e-9))
    assert c_full.dimension == c_schur.dimension
    assert c_full.sequence[:2] == c_schur.sequence[:2]
    # and the seed's literal L_k^nu in x has the same local dimension
    assert lk_system(m, k, 3).local_dimension == g_schur.local_dimension


def test_floating_model_gives_the_exact_answer():
    m = _load("four_bar").substituted()
    joints = tuple(replace(j, screw=tuple(sp.Float(float(e)) for e in j.screw)) for j in m.joints)
    mf = replace(m, joints=joints)
    assert not mf.exact
    red = reduce(mf, 4)
    assert not red.exact
    s = rank_strata(mf, red)
    assert s.strata == [(3, 0)] and s.kinematic is True and s.cones[3].dimension == 0


def test_analyze_reports_strata():
    from pinlocal.analysis import analyze
    from pinlocal.report import analysis_json
    doc = analysis_json(analyze(_load("double_watt")))
    assert doc["rank_strata"] == [{"k": 9, "local_dimension": 0}]
    assert doc["singularity"]["kinematic"] is True


def test_kinematic_singularity_at_a_regular_point_double_parallelogram():
    # Hand-derived: the coupler translates on a circle (parallelogram motion, theta the crank angle);
    # the third crank is redundant, so rank J = 6 - 1 = 5 along the motion, but in the flat
    # configuration all six joints lie on one line: each planar loop has rank 2, rank J = 4.
    # The anti-parallelogram motion of one loop is blocked by the other crank: V is one smooth curve.
    m = pinlocal.load(pinlocal.model_path("double_parallelogram"))
    red = reduce(m, 4)
    s = rank_strata(m, red)
    assert (s.rank, s.max_rank) == (4, 6)
    assert s.strata == [(5, 0), (6, 1)]      # rank 4 only at q0, rank < 6 on all of V
    assert s.kinematic is True
    from pinlocal.analysis import Singularity, analyze
    a = analyze(m)
    assert a.type == "regular" and a.singularity == Singularity(constraint=True, kinematic=True, cspace=False)
    # the parallelogram motion in joint space is linear in theta (relative angles +-theta)
    t = np.array(a.branches[0].tangent)
    v = t / np.max(np.abs(t))
    assert np.allclose(np.abs(v), 1.0)
    for theta in (0.1, 0.4, -0.3):
        assert m.closure_residual(theta * v) < 1e-12
        assert _numeric_rank(m.jacobian(theta * v)) == 5
    assert _numeric_rank(m.jacobian()) == 4
