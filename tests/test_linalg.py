"""The package's one rank routine (pinlocal.linalg) and the reported tolerance object."""
from __future__ import annotations

import flint
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import pinlocal
from pinlocal.analysis import analyze
from pinlocal.report import analysis_json
from pinlocal.linalg import exact_kernel, exact_rank, kernel_basis, numerical_rank, pivots, rref_pivots
from pinlocal.tolerances import DEFAULT_TOLERANCES, Tolerances

small = st.integers(min_value=-4, max_value=4)


@st.composite
def low_rank_integer_matrices(draw):
    """An integer matrix U V with U (m, k), V (k, n): rank <= k, decided by hand below."""
    m = draw(st.integers(1, 5))
    n = draw(st.integers(1, 5))
    k = draw(st.integers(0, min(m, n)))
    U = draw(st.lists(st.lists(small, min_size=k, max_size=k), min_size=m, max_size=m))
    V = draw(st.lists(st.lists(small, min_size=n, max_size=n), min_size=k, max_size=k))
    A = [[sum(U[i][t] * V[t][j] for t in range(k)) for j in range(n)] for i in range(m)]
    return A, k


@settings(max_examples=60, deadline=None)
@given(low_rank_integer_matrices())
def test_exact_and_numerical_rank_agree_on_integer_matrices(mk):
    A, k = mk
    r = exact_rank(A)
    assert r <= k
    # the numerical rank of a small integer matrix equals its exact rank (well separated)
    assert numerical_rank(np.array(A, dtype=float), 1e-9) == r
    ker = exact_kernel(flint.fmpq_mat(A))
    assert len(ker) == len(A[0]) - r
    for v in ker:
        assert all(sum(flint.fmpq(A[i][j]) * v[j] for j in range(len(v))) == 0 for i in range(len(A)))
    piv = rref_pivots(A)
    assert len(piv) == r
    assert exact_rank([[A[i][j] for j in piv] for i in range(len(A))]) == r       # independent columns
    fp = pivots(np.array(A, dtype=float), r, exact=False)
    assert len(fp) == r and exact_rank([[A[i][j] for j in fp] for i in range(len(A))]) == r


def test_numerical_rank_threshold_is_relative_to_the_largest_singular_value():
    for scale in (1e-12, 1.0, 1e12):
        D = np.diag([1.0, 1e-8, 1e-10]) * scale
        assert numerical_rank(D, 1e-9) == 2          # 1e-10 < 1e-9 * s0 <= 1e-8
        assert numerical_rank(D, 1e-7) == 1
    assert numerical_rank(np.diag([1e-3, 1e-11]), 1e-9, reference=1.0) == 1
    assert numerical_rank(np.diag([1e-3, 1e-11]), 1e-9) == 2
    assert numerical_rank(np.zeros((3, 0)), 1e-9) == 0


def test_kernel_basis_is_orthonormal_and_annihilated():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(3, 2)) @ rng.normal(size=(2, 5))
    N = kernel_basis(A)
    assert N.shape == (5, 3)
    assert np.allclose(A @ N, 0, atol=1e-12) and np.allclose(N.T @ N, np.eye(3), atol=1e-12)


def test_tolerances_coerce_and_report():
    assert Tolerances.coerce(None) is DEFAULT_TOLERANCES
    t = Tolerances.coerce(1e-6)
    assert (t.rank, t.zero) == (1e-6, 1e-6) and t.residual == DEFAULT_TOLERANCES.residual
    assert Tolerances.coerce(t) is t
    with pytest.raises(Exception):
        t.rank = 1.0          # frozen


def test_analysis_reports_its_tolerances():
    m = pinlocal.load(pinlocal.model_path("four_bar"))
    a = analyze(m, tol=1e-7)
    assert a.tolerances.rank == 1e-7 and a.reduction.tolerances == a.tolerances
    doc = analysis_json(a)
    assert doc["tolerances"]["rank"] == 1e-7 and doc["tolerances"] == a.tolerances.as_dict()


def test_every_ring_follows_the_protocol_and_the_engine_agrees_on_them():
    from pinlocal.expansion import expand
    from pinlocal.rings import (ExactRing, FloatPolyRing, FSeriesRing, NumericRing, QSeriesRing, Ring,
                                poly_dict)
    for R in (NumericRing(np.zeros((1, 2))), ExactRing(2), FloatPolyRing(2), QSeriesRing(2, 3),
              FSeriesRing(2, 3)):
        assert isinstance(R, Ring)
    # the engine on exact series in u with x = u (identity) equals the exact polynomial expansion
    m = pinlocal.load(pinlocal.model_path("four_bar")).substituted()
    K = 3
    Q = QSeriesRing(m.n, K, [QSeriesRing(m.n, K).var(i) for i in range(m.n)])
    Q._joint = [Q.var(i) for i in range(m.n)]
    es = expand(m, K, ring=Q, check_closure=False)
    ex = expand(m, K)
    for k in range(1, K + 1):
        a = poly_dict(es.loops[0].df[k][0][3], m.n)
        b = poly_dict(ex.loops[0].df[k][0][3], m.n)
        assert a == b
