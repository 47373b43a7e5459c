"""Differentials of the Jacobian minors (seed eq. dm), pinlocal.minors.

Independent references:
* the seed's printed lists for the 4-bar (section Examples, "Analysis of L_i"), transcribed below;
* a sympy brute force that builds J(q0 + t x) from closed-form exponentials (Rodrigues), not from
  the engine, and differentiates its minors in t;
* finite differences of det J(q0 + t x)[alpha, beta] with Mechanism.jacobian (numpy), on the
  double-Watt and on random small mechanisms (hypothesis), including every minor the structural
  analysis skipped.
"""
from itertools import combinations
from math import comb, factorial

import numpy as np
import sympy as sp
from hypothesis import given, settings, strategies as st

import pinlocal
from pinlocal.mechanism import Joint, Loop, Mechanism
from pinlocal.minors import minor_differentials, seed_minor_count, det_c, compositions
from pinlocal.report import minor_sympy, minors_json, minors_text

x1, x2, x3, x4 = sp.symbols("x1:5")
L = sp.Symbol("L")

# seed, "Analysis of L_i" of the 4-bar: {d m} and {d^3 m}, in the printed order
SEED_DM = [-L**2 * x2, -L**2 * (2 * x2 + x3), -L**2 * x2, L**2 * x3]
SEED_D3M = [L**2 * x2**3, L**2 * (2 * x2**3 + 3 * x2**2 * x3 + 3 * x2 * x3**2 + x3**3), -L**2 * x3**3,
            L**2 * x2 * (x2**2 + 3 * x2 * x3 + 3 * x3**2)]


def _four_bar():
    return pinlocal.load(pinlocal.model_path("four_bar"))


def _exprs(result, nu):
    return [sp.expand(minor_sympy(result, m.differentials[nu], nu)) for m in result.nonzero(nu)]


def test_four_bar_first_differentials_match_seed_in_printed_order():
    r = minor_differentials(_four_bar(), 3, 3)
    got = _exprs(r, 1)
    assert [sp.expand(g - w) for g, w in zip(got, SEED_DM)] == [0] * 4
    assert len(got) == 4


def test_four_bar_third_differentials_match_seed_as_a_set():
    # the printed list has its last two entries in the other order (column triples 234, 134)
    r = minor_differentials(_four_bar(), 3, 3)
    got = _exprs(r, 3)
    assert len(got) == 4
    assert sorted(map(str, got)) == sorted(str(sp.expand(w)) for w in SEED_D3M)
    assert [sp.expand(g - w) for g, w in zip(got, [SEED_D3M[i] for i in (0, 1, 3, 2)])] == [0] * 4


def test_four_bar_second_differentials_vanish_and_counts():
    r = minor_differentials(_four_bar(), 3, 3)
    assert r.nonzero(2) == []
    assert all(m.differentials[2].is_zero() for m in r.minors)
    assert r.seed_count == comb(6, 3) * comb(4, 3) == 80
    # planar loop: only the rows wz, vx, vy (2, 3, 4) can carry a non-zero minor
    assert r.formed == 4 and {m.rows for m in r.minors} == {(2, 3, 4)}
    doc = minors_json(r)
    assert doc["k"] == 3 and doc["minors"] == 80
    assert [d["degree"] for d in doc["differentials"]] == [1, 2, 3]
    assert doc["differentials"][1]["polynomials"] == []
    # -L^2 x2: exponents over x1..x4 then L
    assert doc["differentials"][0]["polynomials"][0] == [[[0, 1, 0, 0, 2], "-1"]]
    assert "joints 1,2,3" in minors_text(r)


def _sym_exp(w, v, q):
    """Closed-form exp(q hat(Y)) for a unit-axis revolute (w != 0) or prismatic (w = 0) screw."""
    w = sp.Matrix(w)
    v = sp.Matrix(v)
    if w.norm() == 0:
        return sp.eye(3), v * q
    W = sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    R = sp.eye(3) + sp.sin(q) * W + (1 - sp.cos(q)) * W * W
    p = (sp.eye(3) - R) * w.cross(v) + w * (w.T * v)[0] * q
    return R, p


def _sym_jacobian(mech, xs, t):
    """J(t x) built from closed-form exponentials and adjoints (independent of the engine)."""
    n = mech.n
    J = sp.zeros(6 * mech.gamma, n)
    for l, loop in enumerate(mech.loops):
        R, p = sp.eye(3), sp.zeros(3, 1)
        for j, s in zip(loop.joints, loop.signs):
            Y = [sp.sympify(e) for e in mech.joints[j].screw]
            Rj, pj = _sym_exp(Y[:3], Y[3:], s * t * xs[j])
            R, p = R * Rj, R * pj + p
            w = sp.Matrix(Y[:3])
            v = sp.Matrix(Y[3:])
            P = sp.Matrix([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
            col = list(R * w) + list(P * R * w + R * v)
            for c in range(6):
                J[6 * l + c, j] += s * col[c]
    return J


def test_four_bar_against_sympy_brute_force_with_symbolic_L():
    m = _four_bar()
    t = sp.Symbol("t")
    xs = [x1, x2, x3, x4]
    J = _sym_jacobian(m, xs, t)
    r = minor_differentials(m, 3, 3)
    by_key = {(mm.rows, mm.cols): mm for mm in r.minors}
    for rows in combinations(range(6), 3):
        for cols in combinations(range(4), 3):
            d = sp.series(J.extract(list(rows), list(cols)).det(), t, 0, 4).removeO()
            for nu in (1, 2, 3):
                want = sp.expand(d.coeff(t, nu) * factorial(nu))
                mm = by_key.get((rows, cols))
                got = sp.expand(minor_sympy(r, mm.differentials[nu], nu)) if mm else 0
                assert sp.expand(got - want) == 0, (rows, cols, nu)


_TS = 0.05 * np.cos(np.pi * (np.arange(31) + 0.5) / 31)
_FIT = np.linalg.pinv(np.vander(_TS / 0.05, 17, increasing=True))   # least-squares degree-16 fit


def _jacobians(mech, x):
    return np.array([mech.jacobian(t * x) for t in _TS])


def _fd_differentials(Js, rows, cols, N):
    """nu-th t-derivatives of det J(t x)[rows, cols] at 0 from a Chebyshev fit (finite differences)."""
    vals = np.linalg.det(Js[:, list(rows)][:, :, list(cols)])
    c = _FIT @ vals
    return [c[nu] / 0.05 ** nu * factorial(nu) for nu in range(1, N + 1)]


def test_double_watt_nine_minors_formed_and_finite_differences():
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    r = minor_differentials(m, 9, 3)
    assert r.seed_count == 486200 == comb(18, 9) * comb(10, 9)
    # three planar loops: rows (wz, vx, vy) of each, one per column set of 9 joints
    assert r.formed == 10
    rng = np.random.default_rng(1)
    for _ in range(3):
        x = rng.normal(size=10)
        Js = _jacobians(m, x)
        for mm in r.minors:
            fd = _fd_differentials(Js, mm.rows, mm.cols, 3)
            got = [r.series.ops.evaluate(mm.differentials[nu], x) for nu in (1, 2, 3)]
            np.testing.assert_allclose(got, fd, rtol=1e-6, atol=1e-6)


def test_seed_printed_coefficient_is_a_slip():
    # nu!/(a! n_1! ... n_nu!) halves the a = (1, 1) terms of d^2 m: finite differences side with Leibniz
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    true = minor_differentials(m, 9, 2)
    seed = minor_differentials(m, 9, 2, coefficient="seed")
    x = np.random.default_rng(2).normal(size=10)
    mm, ms = true.minors[0], seed.minors[0]
    fd = _fd_differentials(_jacobians(m, x), mm.rows, mm.cols, 2)
    assert abs(true.series.ops.evaluate(mm.differentials[2], x) - fd[1]) < 1e-6 * max(1, abs(fd[1]))
    assert abs(seed.series.ops.evaluate(ms.differentials[2], x) - fd[1]) > 1e-3 * abs(fd[1])
    # first differentials agree (a single 1 in a)
    assert (mm.differentials[1] - ms.differentials[1]).is_zero()


def test_det_and_compositions_helpers():
    M = [[2, 0, 1], [1, 3, 2], [1, 1, 1]]
    assert det_c(M, 0) == round(np.linalg.det(np.array(M)))
    assert len(list(compositions(3, 4))) == comb(3 + 3, 3)


# ------------------------------------------------------------------ random mechanisms

def _unit(s, t):
    d = 1 + s * s + t * t
    return [2 * s / d, 2 * t / d, (1 - s * s - t * t) / d]


@st.composite
def small_mechanisms(draw):
    """One or two loops of 3..5 revolute/prismatic joints (closed at q = 0), exact or floating."""
    n = draw(st.integers(3, 5))
    floating = draw(st.booleans())
    planar = draw(st.booleans())
    joints = []
    for i in range(n):
        if planar:
            w = [sp.Integer(0), sp.Integer(0), sp.Integer(1)]
        else:
            s = sp.Rational(draw(st.integers(-3, 3)), draw(st.integers(1, 3)))
            t = sp.Rational(draw(st.integers(-3, 3)), draw(st.integers(1, 3)))
            w = _unit(s, t)
        p = [sp.Rational(draw(st.integers(-4, 4)), draw(st.integers(1, 2))) for _ in range(2)] + \
            [sp.Integer(0) if planar else sp.Rational(draw(st.integers(-4, 4)), 2)]
        prismatic = (not planar) and draw(st.integers(0, 4)) == 0
        if prismatic:
            Y = [sp.Integer(0)] * 3 + list(w)
        else:
            pv = sp.Matrix(p).cross(sp.Matrix(w))
            Y = list(w) + list(pv)
        if floating:
            Y = [sp.Float(float(e) * (1 + 1e-3 * (i + 1)) if k >= 3 else float(e)) for k, e in enumerate(Y)]
        joints.append(Joint(name=str(i + 1), type="prismatic" if prismatic else "revolute", screw=tuple(Y)))
    loops = [Loop("A", tuple(range(n)), tuple([1] * n))]
    if n >= 4 and draw(st.booleans()):
        loops.append(Loop("B", (0, 1, n - 1), (1, -1, 1)))
    return Mechanism(name="random", joints=tuple(joints), loops=tuple(loops))


@settings(max_examples=20, deadline=None)
@given(small_mechanisms(), st.integers(1, 4), st.integers(0, 10_000))
def test_random_mechanisms_against_finite_differences(mech, k, seed):
    k = min(k, mech.n)
    N = 2
    r = minor_differentials(mech, k, N)
    rng = np.random.default_rng(seed)
    x = rng.normal(size=mech.n) / np.sqrt(mech.n)
    formed = {(mm.rows, mm.cols): mm for mm in r.minors}
    assert r.seed_count == seed_minor_count(mech, k)
    scale = max(1.0, float(np.max(np.abs(mech.jacobian())))) ** k
    Js = _jacobians(mech, x)
    for rows in combinations(range(6 * mech.gamma), k):
        for cols in combinations(range(mech.n), k):
            fd = _fd_differentials(Js, rows, cols, N)
            mm = formed.get((rows, cols))
            got = [r.series.ops.evaluate(mm.differentials[nu], x) if mm else 0.0 for nu in range(1, N + 1)]
            # skipped minors must vanish identically; formed ones must match
            np.testing.assert_allclose(got, fd, rtol=1e-5, atol=1e-6 * scale)
